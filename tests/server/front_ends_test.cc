// One definition per kind behind every front end. For every field of every kind's
// table (RunKind::fields(), CommonFields()), a value just below its minimum, one
// just above its maximum and valid ones, given to `imucal run KIND` and to POST
// /v1/calibrate of the real service: the same verdict and the same words. And
// `imucal run KIND --json` prints the document the service stores when the same
// files are uploaded with the same fields.
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>

#include "domain/run_kind.h"
#include "tests/file_helpers.h"
#include "tests/server/service_fixture.h"

namespace imucal::testing {
namespace {

using nlohmann::json;

struct Printed {
  int exit_code = -1;
  std::string out, err;
};

std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// Runs `args` (already quoted) and keeps what it printed, in files under `dir`.
Printed RunCommandLine(const std::string& args, const std::filesystem::path& dir) {
  const std::string out = (dir / "stdout").string(), err = (dir / "stderr").string();
  const int status = std::system((args + " >" + out + " 2>" + err).c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(out), Slurp(err)};
}

// A kind's recordings on disk and the fields every request of it carries.
struct KindInputs {
  std::vector<std::filesystem::path> files;
  std::map<std::string, std::string> fields;
};

// A value `f` holds just outside `bound` (a relative step of 1e-4, at least 1e-7),
// as fields spell numbers: the step shows in its ten digits.
double JustOutside(double bound, bool above) {
  const double step = 1e-4 * std::max(std::abs(bound), 1e-3);
  return above ? bound + step : bound - step;
}

struct FieldCase {
  std::string field, value;
};

// The values tried for a field: out of its bounds (or not one of its choices, or
// too long) and within them.
std::vector<FieldCase> CasesOf(const FieldSpec& f) {
  const std::string name(f.name);
  std::vector<FieldCase> cases;
  switch (f.type) {
    case FieldSpec::Type::kNumber:
      cases.push_back({name, OptionNumber(JustOutside(f.bounds.min, false))});
      cases.push_back({name, OptionNumber(JustOutside(f.bounds.max, true))});
      cases.push_back({name, "five"});
      cases.push_back({name, f.default_value.empty()
                                 ? OptionNumber(f.bounds.min + 0.25 * (f.bounds.max - f.bounds.min))
                                 : f.default_value});
      break;
    case FieldSpec::Type::kChoice:
      cases.push_back({name, "no-such-choice"});
      for (std::string_view c : f.choices) cases.push_back({name, std::string(c)});
      break;
    case FieldSpec::Type::kTime:
      cases.push_back({name, "2024-02-30T10:00:00Z"});
      cases.push_back({name, "2024-03-14T10:00:00Z"});
      break;
    case FieldSpec::Type::kText:
      // A command line cannot carry an argument over 128 KiB (Linux's
      // MAX_ARG_STRLEN): the manifest's 1 MiB bound is tried through the API alone
      // (ServiceTest).
      if (f.max_bytes < 64 * 1024) cases.push_back({name, std::string(f.max_bytes + 1, 'a')});
      cases.push_back({name, "bench 3"});
      break;
  }
  return cases;
}

class FrontEndsTest : public ServiceTest, public ::testing::WithParamInterface<std::string> {
 protected:
  void SetUp() override {
    ServiceTest::SetUp();
    ASSERT_NO_FATAL_FAILURE(StartService());
  }

  const RunKind& Kind() const { return *FindKind(GetParam()); }

  // Simulated recordings of the kind, small enough for dozens of runs.
  void Simulate(KindInputs* in) {
    const std::filesystem::path out = dir_ / "data";
    const std::map<std::string, std::string> flags = {
        {"six_position", "--seconds 20"},
        {"allan", "--seconds 1800 --rate-hz 10"},
        {"rate_table", "--seconds 12 --rate-hz 50"},
        {"multi_position", "--seconds 300 --poses 20"},
        {"thermal", "--rate-hz 10"},
    };
    const Printed sim = RunCommandLine(std::string(IMUCAL) + " simulate --kind " + GetParam() + " --out " +
                                out.string() + " " + flags.at(GetParam()),
                                       dir_);
    ASSERT_EQ(sim.exit_code, 0) << sim.err;
    for (const auto& entry : std::filesystem::directory_iterator(out)) {
      if (entry.path().extension() == ".txt") in->files.push_back(entry.path());
    }
    std::sort(in->files.begin(), in->files.end());
    if (GetParam() == "rate_table") in->fields["manifest"] = Slurp((out / "manifest.json").string());
    if (GetParam() == "multi_position") {
      in->fields["accel_file"] = "acc.txt";
      in->fields["gyro_file"] = "gyro.txt";
    }
  }

  Printed Cli(const KindInputs& in, const std::map<std::string, std::string>& fields) {
    std::string args = std::string(IMUCAL) + " run " + GetParam() + " --json";
    for (const auto& [name, value] : fields) {
      args.append(" ").append(FlagOf(name)).append(" ").append(ShellQuote(value));
    }
    for (const auto& file : in.files) args.append(" ").append(ShellQuote(file.string()));
    return RunCommandLine(args, dir_);
  }

  httplib::Result Api(const std::string& path, const KindInputs& in,
                      const std::map<std::string, std::string>& fields) {
    httplib::MultipartFormDataItems items = {{"kind", GetParam(), "", ""}};
    for (const auto& [name, value] : fields) items.push_back({name, value, "", ""});
    for (const auto& file : in.files) {
      items.push_back({"recording", Slurp(file.string()), file.filename().string(), "text/plain"});
    }
    return Client().Post(path.c_str(), Auth(writer_), items);
  }
};

TEST_P(FrontEndsTest, EveryFieldGetsOneVerdictAndOneMessageFromTheCliAndTheApi) {
  KindInputs in;
  ASSERT_NO_FATAL_FAILURE(Simulate(&in));
  std::vector<FieldCase> cases;
  // The common fields once, with the first kind.
  if (GetParam() == RunKinds().front()->name()) {
    for (const FieldSpec& f : CommonFields()) {
      if (f.name == "kind") continue;
      for (FieldCase& c : CasesOf(f)) cases.push_back(std::move(c));
    }
  }
  for (const FieldSpec& f : Kind().fields()) {
    for (FieldCase& c : CasesOf(f)) cases.push_back(std::move(c));
  }
  int refused = 0, computed = 0;
  for (const FieldCase& c : cases) {
    std::map<std::string, std::string> fields = in.fields;
    fields[c.field] = c.value;
    const std::string what = c.field + " = " + c.value.substr(0, 40);
    const Printed cli = Cli(in, fields);
    const httplib::Result api = Api("/v1/calibrate", in, fields);
    ASSERT_TRUE(api) << what;
    const json body = json::parse(api->body);
    if (api->status == 200) {
      ++computed;
      EXPECT_EQ(cli.exit_code, 0) << what << "\n" << cli.err;
      json cli_doc = json::parse(cli.out, nullptr, false);
      json api_doc = body;
      cli_doc.erase("recorded_at");  // printed for imucal drift; a record field in the service
      api_doc.erase("content_sha256");
      api_doc.erase("inputs");
      EXPECT_EQ(cli_doc, api_doc) << what;
      continue;
    }
    ++refused;
    EXPECT_NE(cli.exit_code, 0) << what;
    EXPECT_EQ(cli.err, "imucal run " + GetParam() + ": " + body.value("detail", "") + "\n")
        << what << " (HTTP " << api->status << ")";
  }
  // Each field was refused outside its bounds and accepted within them.
  EXPECT_GE(refused, static_cast<int>(Kind().fields().size()));
  EXPECT_GE(computed, static_cast<int>(Kind().fields().size()) / 2);
}

TEST_P(FrontEndsTest, RunJsonPrintsTheDocumentTheServiceStores) {
  KindInputs in;
  ASSERT_NO_FATAL_FAILURE(Simulate(&in));
  const Printed cli = Cli(in, in.fields);
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  const json printed = json::parse(cli.out);
  const std::string serial = "SIM00001";  // the simulator's (a 't x y z' file names none)
  const httplib::Result up = Api("/v1/devices/" + serial + "/runs", in, in.fields);
  ASSERT_TRUE(up);
  ASSERT_EQ(up->status, 201) << up->body;
  const std::int64_t run_id = std::stoll(json::parse(up->body)["run_id"].get<std::string>());
  Result<std::optional<StoredRun>> stored = service_->store().GetRun(serial, run_id);
  ASSERT_TRUE(stored.ok() && *stored) << stored.status().message();
  EXPECT_EQ(printed, json::parse((*stored)->calibration_json));
}

// Recordings are known by name in both front ends: two of one name are refused
// alike (the command line takes a file's name without its folder, as an upload does).
TEST_F(ServiceTest, TwoRecordingsOfOneNameAreRefusedAlikeByTheCliAndTheApi) {
  ASSERT_NO_FATAL_FAILURE(StartService());
  const std::string text = "PacketCounter\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\n";
  for (const char* folder : {"a", "b"}) {
    std::filesystem::create_directories(dir_ / folder);
    std::ofstream(dir_ / folder / "pose.txt") << text;
  }
  const Printed cli = RunCommandLine(std::string(IMUCAL) + " run six_position " +
                                         ShellQuote((dir_ / "a" / "pose.txt").string()) + " " +
                                         ShellQuote((dir_ / "b" / "pose.txt").string()),
                                     dir_);
  httplib::MultipartFormDataItems items = {{"recording", text, "pose.txt", "text/plain"},
                                           {"recording", text, "pose.txt", "text/plain"}};
  const httplib::Result api = Client().Post("/v1/calibrate", Auth(writer_), items);
  ASSERT_TRUE(api);
  EXPECT_EQ(api->status, 400);
  const std::string detail = json::parse(api->body).value("detail", "");
  EXPECT_NE(detail.find("two recordings are named 'pose.txt'"), std::string::npos) << detail;
  EXPECT_EQ(cli.exit_code, 2);
  EXPECT_EQ(cli.err, "imucal run six_position: " + detail + "\n");
}

std::vector<std::string> KindNameList() {
  std::vector<std::string> names;
  for (const RunKind* k : RunKinds()) names.emplace_back(k->name());
  return names;
}

INSTANTIATE_TEST_SUITE_P(Kinds, FrontEndsTest, ::testing::ValuesIn(KindNameList()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace imucal::testing
