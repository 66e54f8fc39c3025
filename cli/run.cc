// imucal run KIND: a run of any kind on recordings on disk, through the kind's own
// module (domain/kinds/), the one the service computes uploads with. Its flags are the
// kind's fields (FlagOf), read and bounded by the same RunFields::Read, so a value
// gets the same verdict and words as in an upload; --json prints the document the
// service stores for the same files and fields.
#include "cli/run.h"

#include <algorithm>
#include <deque>
#include <filesystem>
#include <iostream>
#include <variant>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/file_io.h"
#include "cli/report.h"
#include "core/messages.h"

namespace imucal::cli {
namespace {

using nlohmann::json;

// The fields a command line gives as flags: the common ones but kind, and the
// kind's, but those the command spells its own way (`own`).
std::vector<const FieldSpec*> FlagFields(const RunKind& kind, const OwnFields& own) {
  std::vector<const FieldSpec*> fields;
  const auto add = [&](const FieldSpec& f) {
    if (f.name != "kind" && std::find(own.begin(), own.end(), f.name) == own.end()) {
      fields.push_back(&f);
    }
  };
  for (const FieldSpec& f : CommonFields()) add(f);
  for (const FieldSpec& f : kind.fields()) add(f);
  return fields;
}

std::string FieldHelp(const FieldSpec& f) {
  std::string value;
  switch (f.type) {
    case FieldSpec::Type::kNumber: value = f.unit.empty() ? "X" : std::string(f.unit); break;
    case FieldSpec::Type::kTime: value = "RFC3339"; break;
    case FieldSpec::Type::kText: value = "TEXT"; break;
    case FieldSpec::Type::kChoice:
      for (std::string_view c : f.choices) value += (value.empty() ? "" : "|") + std::string(c);
      break;
  }
  std::string line = "  " + FlagOf(f.name) + " " + value;
  line.resize(std::max<std::size_t>(line.size() + 1, 36), ' ');
  line += std::string(f.help);
  std::string notes;
  if (f.type == FieldSpec::Type::kNumber) {
    notes = OptionNumber(f.bounds.min) + " to " + OptionNumber(f.bounds.max);
  }
  if (!f.default_value.empty()) notes += (notes.empty() ? "" : "; ") + ("default " + f.default_value);
  return line + (notes.empty() ? "" : " (" + notes + ")") + "\n";
}

// "[LABEL=]FILE": the file, and the pose a label before '=' states.
Result<std::pair<std::string, std::optional<Orientation>>> FileArg(const std::string& arg) {
  const std::size_t eq = arg.find('=');
  if (eq == std::string::npos) return std::pair{arg, std::optional<Orientation>()};
  const std::optional<Orientation> label = ParseOrientation(arg.substr(0, eq));
  if (!label) {
    return Status::InvalidInput(text::Quote(arg) + ": the label before '=' must be one of +x -x "
                                "+y -y +z -z (a path with '=' in it: write it as ./PATH)");
  }
  return std::pair{arg.substr(eq + 1), label};
}

}  // namespace

std::string KindUsage(const char* command, const RunKind& kind, std::string_view files,
                      const OwnFields& own) {
  std::string usage = std::string("usage: imucal ") + command + " [FLAG VALUE ...] [--json] " +
                      (files.empty() ? "[LABEL=]FILE..." : std::string(files)) + "\n  FILE: " +
                      std::string(kind.recordings()) + "\n";
  for (const FieldSpec* f : FlagFields(kind, own)) usage += FieldHelp(*f);
  usage += "  --json                            print the document the service stores";
  return usage;
}

std::vector<FlagSpec> KindFlags(const RunKind& kind, std::vector<FlagSpec> flags,
                                const OwnFields& own) {
  for (const FieldSpec* f : FlagFields(kind, own)) flags.push_back({FlagOf(f->name).substr(2), true});
  flags.push_back({"json", false});
  flags.push_back({"help", false});
  return flags;
}

int RunOnFiles(const char* command, const RunKind& kind, const Args& args,
               std::map<std::string, json> values, const std::vector<std::string>& files) {
  OwnFields own;
  for (const auto& [name, value] : values) own.push_back(name);
  for (const FieldSpec* f : FlagFields(kind, own)) {
    const std::vector<std::string> given = args.All(FlagOf(f->name).substr(2));
    if (given.size() > 1) return Fail(command, "field " + std::string(f->name) + " is given twice", 2);
    if (!given.empty()) values[std::string(f->name)] = given.front();
  }
  Result<RunFields> fields = RunFields::Read(values, true, kind.name(), kind.fields());
  if (!fields.ok()) return Fail(command, fields.status().message(), 2);
  if (files.empty()) return Fail(command, "no recordings: give " + std::string(kind.recordings()), 2);

  // Opened first, so that a missing file costs no reading; each read piece by piece
  // when the kind asks, never held whole.
  std::deque<InputFile> opened;
  std::vector<RecordingText> recordings;
  for (const std::string& arg : files) {
    Result<std::pair<std::string, std::optional<Orientation>>> file = FileArg(arg);
    if (!file.ok()) return Fail(command, file.status().message(), 2);
    Result<InputFile> input = InputFile::Open(file->first);
    if (!input.ok()) return Fail(command, input.status().message());
    const InputFile* held = &opened.emplace_back(std::move(input.value()));
    // Named as an upload names it: the file's own name, without its folder.
    const std::string name = std::filesystem::path(file->first).filename().string();
    for (const RecordingText& r : recordings) {
      if (r.name == name) return Fail(command, TwoRecordingsNamed(name).message(), 2);
    }
    recordings.push_back({name, {}, file->second,
                          [held](const RecordingText::PieceSink& sink) { return held->Read(sink); },
                          held->size()});
  }
  Result<ComputedRun> run = kind.Compute(RunInputs{*fields, std::move(recordings), {}, nullptr});
  if (!run.ok()) return Fail(command, run.status().message());
  if (args.Has("json")) {
    json document = run->document;
    // Kept beside the document by the service; here for `imucal drift`, which orders
    // the runs by it.
    if (const std::optional<std::string> at = fields->Text("recorded_at")) document["recorded_at"] = *at;
    std::cout << document.dump(2) << "\n";
  } else {
    std::cout << std::visit([](const auto& result) { return Report(result); }, run->result);
  }
  return 0;
}

int RunKindCommand(const char* command, const RunKind& kind, int argc, char** argv) {
  Result<Args> args = Args::Parse(argc, argv, 0, KindFlags(kind, {}, {}));
  const std::string usage = KindUsage(command, kind, "", {});
  if (!args.ok()) return Fail(command, args.status().message() + "\n" + usage, 2);
  if (args->Has("help")) {
    std::cout << usage << "\n";
    return 0;
  }
  return RunOnFiles(command, kind, *args, {}, args->positional());
}

int Run(int argc, char** argv) {
  if (argc < 1 || std::string_view(argv[0]) == "--help") {
    const bool help = argc >= 1;
    (help ? std::cout : std::cerr) << "usage: imucal run KIND [FLAG VALUE ...] [--json] FILE...\n"
                                      "  KIND: " << KindNames()
                                   << "\n'imucal run KIND --help' shows a kind's flags.\n";
    return help ? 0 : 2;
  }
  const RunKind* kind = FindKind(argv[0]);
  if (kind == nullptr) {
    return Fail("run", text::Quote(argv[0]) + " is not a kind: one of " + KindNames(), 2);
  }
  const std::string command = "run " + std::string(kind->name());
  return RunKindCommand(command.c_str(), *kind, argc - 1, argv + 1);
}

}  // namespace imucal::cli
