// Route matching.
#include "http/router.h"

#include <algorithm>

#include "http/http_head.h"

namespace imucal {
namespace {

std::vector<std::string_view> Split(std::string_view path) {
  std::vector<std::string_view> segments;
  if (path.empty() || path[0] != '/') return segments;
  for (std::size_t pos = 1;;) {
    const std::size_t slash = path.find('/', pos);
    segments.push_back(path.substr(pos, slash == std::string_view::npos ? slash : slash - pos));
    if (slash == std::string_view::npos) return segments;
    pos = slash + 1;
  }
}

bool IsParameter(const std::string& segment) {
  return segment.size() > 2 && segment.front() == '{' && segment.back() == '}';
}

}  // namespace

const std::string& PathParams::operator[](std::string_view name) const {
  static const std::string kEmpty;
  for (const auto& [n, v] : values_) {
    if (n == name) return v;
  }
  return kEmpty;
}

void Router::Add(std::string_view method, std::string_view path_template, int id) {
  Route route{std::string(method), std::string(path_template), {}, id};
  for (std::string_view s : Split(path_template)) route.segments.emplace_back(s);
  routes_.push_back(std::move(route));
}

Router::Match Router::Find(std::string_view method, std::string_view raw_path) const {
  const std::vector<std::string_view> segments = Split(raw_path);
  Match match;
  std::vector<std::string> allowed;
  for (const Route& route : routes_) {
    if (route.segments.size() != segments.size()) continue;
    bool same = true;
    for (std::size_t i = 0; same && i < segments.size(); ++i) {
      same = IsParameter(route.segments[i]) ? !segments[i].empty() : route.segments[i] == segments[i];
    }
    if (!same) continue;
    match.path_template = route.path_template;
    allowed.push_back("OPTIONS");  // every known path answers it (HttpApi: CORS preflights)
    const bool method_matches = route.method == method || (route.method == "GET" && method == "HEAD");
    if (!method_matches) {
      allowed.push_back(route.method);
      if (route.method == "GET") allowed.push_back("HEAD");
      continue;
    }
    match.id = route.id;
    for (std::size_t i = 0; i < segments.size(); ++i) {
      const std::string& s = route.segments[i];
      if (IsParameter(s)) {
        match.params.Add(std::string_view(s).substr(1, s.size() - 2),
                         PercentDecode(segments[i], false));
      }
    }
    return match;
  }
  std::sort(allowed.begin(), allowed.end());
  allowed.erase(std::unique(allowed.begin(), allowed.end()), allowed.end());
  for (const std::string& m : allowed) match.allow += (match.allow.empty() ? "" : ", ") + m;
  return match;
}

}  // namespace imucal
