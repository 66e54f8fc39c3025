// Reader for Xsens MT Manager text exports and CSV files whose header names the columns.
#pragma once

#include <string>
#include <string_view>

#include "core/recording.h"
#include "core/status.h"
#include "core/units.h"

namespace imucal {

// Parses `text`, the whole content of a file called `source`:
//  - optional UTF-8 BOM; lines end in LF or CRLF;
//  - optional header lines starting with "//" (Xsens) or "#"; "key: value" facts
//    DeviceId, ProductCode and Update Rate are kept, in the short ("// Update Rate:")
//    and the long 12-line ("//  DeviceId:") Xsens forms alike;
//  - one line of column names, whose delimiter (tab, comma, semicolon, else
//    spaces) is the delimiter of every row;
//  - rows. With tab, comma or semicolon every delimiter separates two fields and an
//    empty field is a missing value (NaN); with spaces, runs of blanks separate fields.
//    NaN (any case) is a missing value too, counted per channel (Recording::missing);
//    a time column with a missing value is dropped (Recording::time_missing).
//    Only the columns below are parsed: the others' content cannot refuse a file.
// Columns are found by name, case-insensitively: Acc_X/accel_x/acc_x/ax (likewise y,
// z), Gyr_X/gyro_x/gyr_x/gx, time/time_s/t/timestamp (seconds) or SampleTimeFine
// (Xsens 10 kHz ticks, unwrapped), Temperature/temp. Readings are converted from
// `units` to SI. Errors name the source, the line, the column and the field.
// `columns` says which columns besides the six channels the caller uses; the rest
// are skipped unread.
struct ReadColumns {
  bool time = true;
  bool temperature = true;
};
Result<Recording> ReadXsensText(std::string_view text, const std::string& source,
                                const InputUnits& units, ReadColumns columns = {});

}  // namespace imucal
