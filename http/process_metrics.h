// The process's own metrics in Prometheus' standard names (process_cpu_seconds_total,
// process_resident_memory_bytes, process_virtual_memory_bytes, process_open_fds,
// process_max_fds, process_start_time_seconds), read from Linux's /proc at each
// scrape, and imucal_build_info. A figure /proc does not give is left out.
#pragma once

#include <string>

namespace imucal {

std::string RenderProcessMetrics();

}  // namespace imucal
