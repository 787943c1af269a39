#pragma once

// Limits checked before a third-party parser sees a file. TinyXML (under
// urdfdom) and OpenCV's FileStorage parse nested elements and collections by
// recursion, so a file nested some 50,000 levels deep overflows the stack
// (SIGSEGV) before the parser can report anything. A linear pre-scan of the
// text, without recursion, bounds the nesting depth from above; a file deeper
// than kMaxNestingDepth or larger than kMaxInputFileBytes is refused with an
// error naming it, the value found and the limit.
//
// No file vilc reads comes close: a URDF nests 3 elements (robot > joint >
// origin), a camera file 3 levels (a matrix's data list inside a mapping), and
// the largest shipped file is a few kilobytes.

#include <cstddef>
#include <string>
#include <string_view>

#include "vilc/util/status.h"

namespace vilc {

// Deepest nesting accepted in an XML or YAML input (elements, or block and
// flow collections). TinyXML and OpenCV need well under 1 KiB of stack per
// level, so 64 levels are far from the 8 MiB stack of any vilc thread.
inline constexpr int kMaxNestingDepth = 64;
// Largest URDF or camera file accepted (16 MiB).
inline constexpr std::size_t kMaxInputFileBytes = std::size_t{16} << 20;

// An upper bound on the element nesting depth of XML text, as TinyXML would
// parse it: every `<name` opens an element, `</` and `/>` close one;
// comments, CDATA sections, `<?...>` and `<!...>` are skipped, and quoted
// attribute values are read over. Never below the true depth.
int XmlNestingDepth(std::string_view text);

// An upper bound on the nesting depth of YAML text, as yaml-cpp or OpenCV
// would parse it: twice the block depth (one level per deeper indentation and
// per sequence entry `-`; a block sequence may sit at its key's indentation,
// so one step can hold two levels), plus the `:` of the line (OpenCV nests
// `a: b: c` as maps), plus the open `[` and `{` collections. Opening brackets
// and colons count even inside quotes and comments, closing brackets only
// outside them, so no quoting can hide nesting. Never below the true depth.
int YamlNestingDepth(std::string_view text);

enum class NestedSyntax { kXml, kYaml };

// Ok, or a ParseError naming `source` (no prefix when empty) and the size or
// the nesting depth found and its limit, or the offset of a NUL byte.
Status CheckStructuredText(std::string_view text, NestedSyntax syntax, const std::string& source);

// ReadTextFile, refusing a file larger than `max_bytes` before reading it.
StatusOr<std::string> ReadBoundedTextFile(const std::string& path,
                                          std::size_t max_bytes = kMaxInputFileBytes);

}  // namespace vilc
