// What the store does the same over both engines, on their primitives.
#include "domain/store.h"

namespace imucal {

Result<std::optional<StoredRun>> Store::CurrentRun(const std::string& device,
                                                   const std::string& kind) {
  Result<std::optional<StoredRun>> released = ReleasedRun(device, kind);
  if (!released.ok() || *released) return released;
  return LatestRun(device, kind);
}

Result<std::vector<DeviceRecord>> Store::ListDevices(int limit,
                                                     const std::optional<std::string>& after_serial) {
  Result<std::vector<std::string>> serials = DeviceSerials(limit, after_serial);
  if (!serials.ok()) return serials.status();
  std::vector<DeviceRecord> devices;
  for (const std::string& serial : *serials) {
    Result<std::optional<DeviceRecord>> d = GetDevice(serial);
    if (!d.ok()) return d.status();
    if (*d) devices.push_back(std::move(**d));
  }
  return devices;
}

}  // namespace imucal
