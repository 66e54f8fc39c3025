// Process metrics from /proc/self and /proc/stat.
#include "http/process_metrics.h"

#include <sys/resource.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace imucal {
namespace {

std::string Metric(const char* name, const char* type, const char* help, double value) {
  char line[512];
  std::snprintf(line, sizeof line, "# HELP %s %s\n# TYPE %s %s\n%s %.15g\n", name, help, name,
                type, name, value);
  return line;
}

// The fields of /proc/self/stat after the command's closing parenthesis (the
// command may hold spaces): field 3 (state) is [0].
std::vector<std::string> StatFields() {
  std::ifstream file("/proc/self/stat");
  std::string text((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  const std::size_t close = text.rfind(')');
  std::vector<std::string> fields;
  if (close == std::string::npos) return fields;
  std::istringstream rest(text.substr(close + 1));
  for (std::string f; rest >> f;) fields.push_back(f);
  return fields;
}

// Boot time, seconds since 1970 (/proc/stat's btime), or -1.
double BootTime() {
  std::ifstream file("/proc/stat");
  for (std::string key; file >> key;) {
    if (key == "btime") {
      double t = -1;
      file >> t;
      return t;
    }
    file.ignore(1 << 20, '\n');
  }
  return -1;
}

}  // namespace

std::string RenderProcessMetrics() {
  std::string out;
  const std::vector<std::string> f = StatFields();
  const double ticks = static_cast<double>(::sysconf(_SC_CLK_TCK));
  const long page = ::sysconf(_SC_PAGESIZE);
  // proc(5): utime 14, stime 15, starttime 22, vsize 23, rss 24, numbered from 1.
  if (f.size() > 21 && ticks > 0) {
    out += Metric("process_cpu_seconds_total", "counter", "User and system CPU time spent, seconds.",
                  (std::stod(f[11]) + std::stod(f[12])) / ticks);
    if (const double boot = BootTime(); boot >= 0) {
      out += Metric("process_start_time_seconds", "gauge",
                    "Start time of the process since 1970, seconds.", boot + std::stod(f[19]) / ticks);
    }
    out += Metric("process_virtual_memory_bytes", "gauge", "Virtual memory size, bytes.",
                  std::stod(f[20]));
    out += Metric("process_resident_memory_bytes", "gauge", "Resident memory size, bytes.",
                  std::stod(f[21]) * static_cast<double>(page));
  }
  std::error_code ec;
  std::size_t fds = 0;
  for (std::filesystem::directory_iterator it("/proc/self/fd", ec), end; !ec && it != end;
       it.increment(ec)) {
    ++fds;
  }
  if (!ec) {
    out += Metric("process_open_fds", "gauge", "Open file descriptors.", static_cast<double>(fds));
  }
  if (struct rlimit limit{}; ::getrlimit(RLIMIT_NOFILE, &limit) == 0) {
    out += Metric("process_max_fds", "gauge", "The most file descriptors the process may open.",
                  static_cast<double>(limit.rlim_cur));
  }
  out += "# HELP imucal_build_info The build of imucald serving, as a label; always 1.\n"
         "# TYPE imucal_build_info gauge\n"
         "imucal_build_info{version=\"" IMUCAL_VERSION "\"} 1\n";
  return out;
}

}  // namespace imucal
