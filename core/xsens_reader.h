// Reader for Xsens MT Manager text exports and CSV files whose header names the columns.
#pragma once

#include <memory>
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
// are skipped unread. The time column can be read only when the header gives no
// update rate (kWithoutRate), for a caller that needs one or the other.
struct ReadColumns {
  enum class Time { kRead, kSkip, kWithoutRate };
  Time time = Time::kRead;
  bool temperature = true;
};
Result<Recording> ReadXsensText(std::string_view text, const std::string& source,
                                const InputUnits& units, ReadColumns columns = {});

// The same reader for a text that arrives in pieces of any size (a file read
// through a reused buffer): Add each piece in order, then Finish once.
// `size_hint` is the text's whole size in bytes when known (0 if not): the
// columns are then sized once, from the first rows' length, instead of grown.
class XsensTextReader {
 public:
  XsensTextReader(const std::string& source, const InputUnits& units, ReadColumns columns = {},
                  std::size_t size_hint = 0);
  XsensTextReader(XsensTextReader&&) noexcept;
  ~XsensTextReader();

  // The first error (it names the line) ends the text: Add and Finish return it again.
  Status Add(std::string_view piece);
  Result<Recording> Finish();

  // The channels and temperatures of the rows read so far, in SI units as Finish
  // gives them, moved out: for a caller that reads a long text in pieces and uses
  // each row once. Finish then holds the rows after the last take (its checks
  // count every row). Times are not taken: read such a text with Time::kSkip.
  Recording TakeRows();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace imucal
