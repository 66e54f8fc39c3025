// A kind of calibration run (six_position, allan, rate_table, multi_position,
// thermal): one module per kind (domain/kinds/NAME.cc) owns its option fields and
// their bounds, its computation over the core, its JSON, and its part in the
// device's lookup and drift. The rest of the service asks the registry (FindKind,
// RunKinds); docs/architecture.md, "Adding a kind of run", lists what a new kind
// adds and the places that still name kinds.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/allan.h"
#include "core/multi_position.h"
#include "core/position_summary.h"
#include "core/rate_table.h"
#include "core/run_to_run.h"
#include "core/six_position.h"
#include "core/thermal.h"
#include "domain/lab_record.h"
#include "domain/run_fields.h"
#include "domain/store.h"

namespace imucal {

// What a kind computes from: the request's fields, read and bounded against the
// kind's specs, and its recordings (or, for kinds that take them, pose summaries).
struct RunInputs {
  const RunFields& fields;
  std::vector<RecordingText> recordings;  // name (the upload's filename) and text
  std::vector<PositionSummary> summaries;  // JSON pose summaries, checked (CheckSummary)
  LabContextSource lab = nullptr;          // for a kind that keeps a lab record; empty: none
};

// A kind's result as core computed it, one alternative per kind: what a front end
// renders besides the document (the command line's report).
using KindResult = std::variant<SixPositionCalibration, RecordingAllan, RateTableCalibration,
                                MultiPositionCalibration, ThermalCalibration>;

// The refusal of a second recording called `name` (kMalformed): an upload's and
// the command line's recordings are known by name.
Status TwoRecordingsNamed(std::string_view name);

struct ComputedRun {
  KindResult result;
  nlohmann::json document;  // the calibration object, with "kind" and "mode"
  // The options that determined it, with the defaults that were applied: stored
  // with the run (inputs.options) and part of its content hash.
  nlohmann::json options;
  std::string device_id;    // the recordings' DeviceId header, when they had one
  std::vector<PositionRecord> positions;  // the poses of a six-position run
};

// The parts of what a device applies (GET /v1/devices/{serial}/calibration), each
// fed by the runs of the kinds that supply it.
enum class Part { kAccelerometer, kGyroscope, kNoise, kThermal };
std::string_view Name(Part part);  // "accelerometer", "gyroscope", "noise", "thermal"

class RunKind {
 public:
  virtual ~RunKind() = default;

  virtual std::string_view name() const = 0;
  virtual std::string_view description() const = 0;  // for messages: "six-position"
  // The recordings it takes, one line for help texts.
  virtual std::string_view recordings() const = 0;

  // The option fields this kind takes besides the common ones (CommonFields()).
  virtual const std::vector<FieldSpec>& fields() const = 0;

  // Whether an application/json upload of pose summaries can stand in for its
  // recordings (six_position: labs that already average).
  virtual bool takes_summaries() const { return false; }

  // Whether its recordings are Xsens exports, which the samples endpoint shows.
  virtual bool has_xsens_recordings() const { return true; }

  // Whether a released run of it gets a certificate (its document has a lab
  // record: uncertainty, as found / as left).
  virtual bool certified() const { return false; }

  // Runs the core. Errors (kInvalidInput) say why the data cannot be calibrated
  // and name the file; kMalformed for fields that contradict one another.
  virtual Result<ComputedRun> Compute(const RunInputs& inputs) const = 0;

  // The part of a device's lookup that a stored document of this kind supplies,
  // in the lookup's form, or nullopt when it does not supply `part` (or this run
  // cannot: a rate-table run without steps about all three axes has no gyroscope).
  virtual std::optional<nlohmann::json> LookupPart(Part part, const nlohmann::json& document) const = 0;
  // Orders the kinds that supply a part: the highest rank wins, then a released
  // run, then the most recent (a rate table's gyroscope, whose scale factor is
  // observed against reference rates, outranks a six-position one). 0: this kind
  // never supplies the part.
  virtual int rank(Part part) const = 0;

  // The parameters run-to-run statistics compare, for a kind that supplies the
  // accelerometer (the drift follows the runs the lookup takes it from), in SI;
  // nullopt for a run whose parameters are not in SI (ADC counts).
  virtual std::optional<RunParameters> DriftParameters(const nlohmann::json& document) const {
    (void)document;
    return std::nullopt;
  }
};

// Every kind, in the order their names are listed in messages.
const std::vector<const RunKind*>& RunKinds();
// The kind called `name`, or nullptr.
const RunKind* FindKind(std::string_view name);
// "six_position, allan, rate_table, multi_position, thermal".
std::string KindNames();
// The kinds that supply `part`, "six_position or multi_position".
std::string KindsSupplying(Part part);
// The kinds whose released runs get a certificate, "six_position and rate_table".
std::string CertifiedKindNames();

// The kinds, one per module (domain/kinds/).
const RunKind& SixPositionKind();
const RunKind& AllanKind();
const RunKind& RateTableKind();
const RunKind& MultiPositionKind();
const RunKind& ThermalKind();

}  // namespace imucal
