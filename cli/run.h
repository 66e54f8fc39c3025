// Running a kind from the command line (cli/run.cc): `imucal run KIND` and the
// commands that are its aliases (calibrate, allan, thermal, ratetable, multipos).
#pragma once

#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/args.h"
#include "domain/run_kind.h"

namespace imucal::cli {

// Fields a command sets from flags of its own instead of the fields' own flags
// (ratetable's manifest from --step or a manifest file).
using OwnFields = std::vector<std::string_view>;

// The kind's fields as flags (--height-m ...) but `own`, --json and --help, after
// `flags`.
std::vector<FlagSpec> KindFlags(const RunKind& kind, std::vector<FlagSpec> flags,
                                const OwnFields& own);
// "usage: imucal COMMAND ...", with the flag, bounds and default of every field but
// `own`; `files` in place of "[LABEL=]FILE..." for a command that names its files
// otherwise.
std::string KindUsage(const char* command, const RunKind& kind, std::string_view files,
                      const OwnFields& own);

// Reads the kind's fields from `args` and `values` (the fields a command set from
// flags of its own, whose own flags are not read), runs the kind on `files` ([LABEL=]FILE) and prints its report
// or, with --json, its document. The exit code: 2 for a refused field or usage.
int RunOnFiles(const char* command, const RunKind& kind, const Args& args,
               std::map<std::string, nlohmann::json> values, const std::vector<std::string>& files);

// COMMAND [flags] [LABEL=]FILE...: the kind's fields, on the files given.
int RunKindCommand(const char* command, const RunKind& kind, int argc, char** argv);

}  // namespace imucal::cli
