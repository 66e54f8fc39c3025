// The refusal of an option outside its bounds.
#include "core/option_bounds.h"

#include "core/messages.h"

namespace imucal {

Status CheckBounds(std::string_view field, double value, const Bounds& bounds) {
  if (bounds.Contains(value)) return Status::Ok();
  return Status::InvalidInput("field " + std::string(field) + ": " +
                              text::Format("%.10g is outside %.10g to %.10g", value, bounds.min,
                                           bounds.max));
}

}  // namespace imucal
