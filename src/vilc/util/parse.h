#pragma once

// Strict parsing of numbers and comma-separated number lists from the
// command line and text files: the whole token must be a finite number.

#include <string>
#include <string_view>
#include <vector>

#include "vilc/util/status.h"

namespace vilc {

// Parses a finite double; rejects trailing characters, NaN and infinity.
StatusOr<double> ParseDouble(std::string_view text);

// Parses "a,b,c" (spaces allowed around items) into finite doubles.
// `expected_count` < 0 accepts any count.
StatusOr<std::vector<double>> ParseDoubleList(std::string_view text, int expected_count = -1);

// Splits on any run of whitespace.
std::vector<std::string_view> SplitWhitespace(std::string_view text);

std::string_view Trim(std::string_view text);

}  // namespace vilc
