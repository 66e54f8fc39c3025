// Flag and environment parsing for imucald.
#include "server/config.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "core/messages.h"
#include "core/number_parse.h"

namespace imucal {
namespace {

bool Contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

Result<long> WholeNumber(const std::string& what, const std::string& text, long min, long max) {
  double v;
  if (!text::ParseDouble(text, &v) || v != std::floor(v) || v < min || v > max) {
    return Status::InvalidInput(what + ": " + text::Quote(text) + " must be a whole number from " +
                                std::to_string(min) + " to " + std::to_string(max));
  }
  return static_cast<long>(v);
}

Result<bool> Boolean(const std::string& what, const std::string& text) {
  if (text == "1" || text == "true" || text == "yes") return true;
  if (text == "0" || text == "false" || text == "no" || text.empty()) return false;
  return Status::InvalidInput(what + ": " + text::Quote(text) + " must be 1/true/yes or 0/false/no");
}

// "scheme://host[:port]" as a browser serializes it in Origin (RFC 6454 §6.2):
// http or https, a lower-case host name (letters, digits, '.', '-') or a bracketed
// IPv6 address, and a port only when it is not the scheme's default.
bool IsOrigin(const std::string& o) {
  const std::size_t sep = o.find("://");
  if (sep == std::string::npos) return false;
  const std::string scheme = o.substr(0, sep);
  if (scheme != "http" && scheme != "https") return false;
  std::string host = o.substr(sep + 3);
  std::string port;
  const std::size_t bracket = host.rfind(']');
  const std::size_t colon = host.rfind(':');
  if (colon != std::string::npos && (bracket == std::string::npos || colon > bracket)) {
    port = host.substr(colon + 1);
    host = host.substr(0, colon);
    if (port.empty() || port.size() > 5 || port[0] == '0' ||
        !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; }) ||
        std::stoi(port) > 65535 || port == (scheme == "http" ? "80" : "443")) {
      return false;
    }
  }
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') {
    return std::all_of(host.begin() + 1, host.end() - 1, [](char c) {
      return (std::isxdigit(static_cast<unsigned char>(c)) && !std::isupper(static_cast<unsigned char>(c))) ||
             c == ':' || c == '.';
    });
  }
  return !host.empty() && host.front() != '.' && host.front() != '-' &&
         std::all_of(host.begin(), host.end(), [](char c) {
           return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '.' || c == '-';
         });
}

Result<std::vector<std::string>> CorsOrigins(const std::string& what, const std::string& text) {
  std::vector<std::string> origins;
  for (std::size_t pos = 0; pos <= text.size();) {
    const std::size_t comma = std::min(text.find(',', pos), text.size());
    const std::string origin = text.substr(pos, comma - pos);
    if (origin != "*" && !IsOrigin(origin)) {
      return Status::InvalidInput(what + ": " + text::Quote(origin) +
                                  " is not an origin: scheme://host[:port] as a browser sends "
                                  "it (http or https, lower case, no default port, no path or "
                                  "trailing '/'), or * for any");
    }
    origins.push_back(origin);
    pos = comma + 1;
  }
  if (origins.size() > 1 && std::find(origins.begin(), origins.end(), "*") != origins.end()) {
    return Status::InvalidInput(what + ": * allows every origin; give it alone");
  }
  return origins;
}

}  // namespace

Result<ParsedFlags> ParseFlags(const std::vector<std::string>& args,
                               const std::vector<std::string>& with_value,
                               const std::vector<std::string>& switches) {
  ParsedFlags out;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg.compare(0, 2, "--") != 0) {
      out.positional.push_back(arg);
      continue;
    }
    const std::size_t eq = arg.find('=');
    const std::string name = arg.substr(2, eq == std::string::npos ? std::string::npos : eq - 2);
    if (Contains(switches, name) && eq == std::string::npos) {
      out.values.insert_or_assign(name, std::string(1, '1'));
    } else if (Contains(with_value, name)) {
      if (eq != std::string::npos) {
        out.values[name] = arg.substr(eq + 1);
      } else if (i + 1 < args.size()) {
        out.values[name] = args[++i];
      } else {
        return Status::InvalidInput("flag --" + name + " needs a value");
      }
    } else {
      return Status::InvalidInput("unknown flag --" + name);
    }
  }
  return out;
}

Result<ServeConfig> ParseServeConfig(const std::vector<std::string>& args, const Environment& env) {
  Result<ParsedFlags> flags =
      ParseFlags(args, {"cors-origins", "db", "db-pool", "listen", "max-connections", "max-upload-mb",
                        "threads"},
                 {"anonymous-read"});
  if (!flags.ok()) return flags.status();
  if (!flags->positional.empty()) {
    return Status::InvalidInput("unexpected argument '" + flags->positional[0] + "'");
  }
  // The flag's value, else the variable's; `what` names the source in messages.
  const auto get = [&](const char* flag, const char* variable,
                       std::string* what) -> std::optional<std::string> {
    if (auto it = flags->values.find(flag); it != flags->values.end()) {
      *what = std::string("--") + flag;
      return it->second;
    }
    if (const char* v = env(variable)) {
      *what = variable;
      return std::string(v);
    }
    return std::nullopt;
  };
  ServeConfig serve;
  ServiceConfig& config = serve.service;
  std::string what;
  if (auto v = get("db", "IMUCAL_DB", &what)) {
    if (v->empty()) {
      return Status::InvalidInput(what + " must name a database: a file or a postgresql:// URI");
    }
    serve.db = *v;
  }
  if (auto v = get("db-pool", "IMUCAL_DB_POOL", &what)) {
    Result<long> n = WholeNumber(what, *v, 1, 256);
    if (!n.ok()) return n.status();
    serve.db_pool = static_cast<int>(*n);
  }
  if (auto v = get("listen", "IMUCAL_LISTEN", &what)) {
    const std::size_t colon = v->rfind(':');
    if (colon == std::string::npos || colon == 0) {
      return Status::InvalidInput(what + ": " + text::Quote(*v) +
                                  " must be HOST:PORT, e.g. 127.0.0.1:8080");
    }
    Result<long> port = WholeNumber(what + " port", v->substr(colon + 1), 0, 65535);
    if (!port.ok()) return port.status();
    config.host = v->substr(0, colon);
    config.port = static_cast<int>(*port);
  }
  if (auto v = get("anonymous-read", "IMUCAL_ANONYMOUS_READ", &what)) {
    Result<bool> b = Boolean(what, *v);
    if (!b.ok()) return b.status();
    config.anonymous_read = *b;
  }
  if (auto v = get("max-upload-mb", "IMUCAL_MAX_UPLOAD_MB", &what)) {
    Result<long> mb = WholeNumber(what, *v, 1, 4096);
    if (!mb.ok()) return mb.status();
    config.max_upload_mb = static_cast<std::size_t>(*mb);
  }
  if (auto v = get("max-connections", "IMUCAL_MAX_CONNECTIONS", &what)) {
    Result<long> n = WholeNumber(what, *v, 1, 65536);
    if (!n.ok()) return n.status();
    config.max_connections = static_cast<std::size_t>(*n);
  }
  if (auto v = get("cors-origins", "IMUCAL_CORS_ORIGINS", &what)) {
    Result<std::vector<std::string>> origins = CorsOrigins(what, *v);
    if (!origins.ok()) return origins.status();
    config.cors_origins = std::move(origins.value());
  }
  if (auto v = get("threads", "IMUCAL_THREADS", &what)) {
    Result<long> n = WholeNumber(what, *v, 1, 1024);
    if (!n.ok()) return n.status();
    config.threads = static_cast<int>(*n);
  }
  return serve;
}

}  // namespace imucal
