// The refusal of an option outside its bounds.
#include "core/option_bounds.h"

#include "core/messages.h"

namespace imucal {

std::string OptionNumber(double value) { return text::Format("%.10g", value); }

Status CheckBounds(std::string_view field, double value, const Bounds& bounds) {
  if (bounds.Contains(value)) return Status::Ok();
  return Status::InvalidInput("field " + std::string(field) + ": " + OptionNumber(value) +
                              " is outside " + OptionNumber(bounds.min) + " to " +
                              OptionNumber(bounds.max))
      .At(PointerToken(field));
}

}  // namespace imucal
