// Text as error messages quote it.
#pragma once

#include <string>

namespace soydem {

// A value as a message quotes it: one over 80 characters (a pasted file, a 100 000-character
// line) is cut to its first 60 and its length, so that the message stays one readable line.
std::string shown(const std::string& s);

}  // namespace soydem
