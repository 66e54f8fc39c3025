// The registry of run kinds.
#include "domain/run_kind.h"

#include <algorithm>

#include "core/messages.h"

namespace imucal {

Status TwoRecordingsNamed(std::string_view name) {
  return Status::Malformed("two recordings are named " + text::Quote(name) +
                           ": give each file a name of its own");
}

std::string_view Name(Part part) {
  switch (part) {
    case Part::kAccelerometer: return "accelerometer";
    case Part::kGyroscope: return "gyroscope";
    case Part::kNoise: return "noise";
    case Part::kThermal: break;
  }
  return "thermal";
}

const std::vector<const RunKind*>& RunKinds() {
  static const std::vector<const RunKind*> kinds = {&SixPositionKind(), &AllanKind(),
                                                    &RateTableKind(), &MultiPositionKind(),
                                                    &ThermalKind()};
  return kinds;
}

const RunKind* FindKind(std::string_view name) {
  const auto& kinds = RunKinds();
  const auto it = std::find_if(kinds.begin(), kinds.end(),
                               [&](const RunKind* k) { return k->name() == name; });
  return it == kinds.end() ? nullptr : *it;
}

std::string KindNames() {
  std::string names;
  for (const RunKind* k : RunKinds()) names += (names.empty() ? "" : ", ") + std::string(k->name());
  return names;
}

std::string KindsSupplying(Part part) {
  std::string names;
  for (const RunKind* k : RunKinds()) {
    if (k->rank(part) > 0) names += (names.empty() ? "" : " or ") + std::string(k->name());
  }
  return names;
}

std::string CertifiedKindNames() {
  std::string names;
  for (const RunKind* k : RunKinds()) {
    if (k->certified()) names += (names.empty() ? "" : " and ") + std::string(k->name());
  }
  return names;
}

}  // namespace imucal
