#pragma once

#include <string>
#include <utility>

// The convention of every config's `bool Valid(std::string* why) const`: false, with
// "field: what" in *why when `why` is set; a part's reason carries the part's name in front
// ("setup.twin.channel.friction: ..."), so a message leads back to the field that is wrong.
namespace pettwin::common {

inline bool Invalid(std::string* why, std::string what) {
  if (why != nullptr) *why = std::move(what);
  return false;
}

// `part.Valid()`, its reason prefixed with `name`.
template <typename Part>
bool PartValid(const char* name, const Part& part, std::string* why) {
  std::string part_why;
  return part.Valid(&part_why) || Invalid(why, std::string(name) + "." + part_why);
}

}  // namespace pettwin::common
