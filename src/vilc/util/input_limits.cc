#include "vilc/util/input_limits.h"

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "vilc/util/file_io.h"

namespace vilc {
namespace {

// Position just past the first `terminator` at or after `from`, or the end.
size_t SkipPast(std::string_view text, size_t from, std::string_view terminator) {
  const size_t at = text.find(terminator, from);
  return at == std::string_view::npos ? text.size() : at + terminator.size();
}

// From the '<' of a start tag at `lt`: the position past its '>' (quoted
// attribute values are read over, as TinyXML reads them) and whether the tag
// closes itself (`/>`). A '<' outside quotes ends the tag where it stands.
size_t SkipStartTag(std::string_view text, size_t lt, bool* self_closing) {
  char quote = 0;
  char previous = 0;
  for (size_t i = lt + 1; i < text.size(); ++i) {
    const char c = text[i];
    if (quote != 0) {
      quote = c == quote ? 0 : quote;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '>') {
      *self_closing = previous == '/';
      return i + 1;
    } else if (c == '<') {
      return i;
    }
    previous = c;
  }
  return text.size();
}

// The YAML scan's state across lines: the indentation columns of the open
// block collections, the open flow collections, the `:` of the current line
// and an open quoted scalar.
struct YamlScan {
  std::vector<size_t> block_columns;
  int flow = 0;
  int line_colons = 0;
  char quote = 0;
  int max_depth = 0;

  int Depth() const { return 2 * static_cast<int>(block_columns.size()) + line_colons + flow; }
  void Note() { max_depth = std::max(max_depth, Depth()); }
  void OpenBlock(size_t column) {
    if (block_columns.empty() || block_columns.back() < column) {
      block_columns.push_back(column);
    }
  }
};

bool IsDigit(char c) { return c >= '0' && c <= '9'; }
bool IsWordChar(char c) {
  return IsDigit(c) || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
}

// Indentation and block sequence entries at the start of a line. OpenCV reads
// every '-' not starting a number as an entry, so `---1` nests three deep.
void ScanBlockStart(std::string_view line, YamlScan* scan) {
  size_t column = line.find_first_not_of(' ');
  if (column == std::string_view::npos || line[column] == '#' || line[column] == '\r') {
    return;  // blank or comment line: no structure
  }
  while (!scan->block_columns.empty() && scan->block_columns.back() > column) {
    scan->block_columns.pop_back();
  }
  scan->OpenBlock(column);
  while (column < line.size() && line[column] == '-' &&
         !(column + 1 < line.size() && (IsDigit(line[column + 1]) || line[column + 1] == '.'))) {
    const size_t content = line.find_first_not_of(" \t", column + 1);
    column = content == std::string_view::npos ? line.size() : content;
    scan->OpenBlock(column);
  }
  scan->Note();
}

// Flow brackets, colons, quotes and comments of one line. Every `:` counts
// (OpenCV nests `a: b: c` as maps), and so does every opening bracket, even
// quoted or in a comment; a closing bracket only outside quotes and comments.
// A quote opens a scalar unless it follows a word character (OpenCV opens one
// at the start of a value only), and a quoted scalar may go on over lines.
void ScanFlow(std::string_view line, YamlScan* scan) {
  bool comment = false;
  char previous = ' ';
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (c == '[' || c == '{' || c == ':') {
      ++(c == ':' ? scan->line_colons : scan->flow);
      scan->Note();
    }
    if (comment) {
      continue;
    }
    if (scan->quote == '"') {
      if (c == '\\') {
        ++i;
      } else if (c == '"') {
        scan->quote = 0;
      }
    } else if (scan->quote == '\'') {
      if (c == '\'' && i + 1 < line.size() && line[i + 1] == '\'') {
        ++i;  // '' is an escaped quote
      } else if (c == '\'') {
        scan->quote = 0;
      }
    } else if (c == '#') {
      comment = true;
    } else if ((c == '"' || c == '\'') && !IsWordChar(previous)) {
      scan->quote = c;
    } else if ((c == ']' || c == '}') && scan->flow > 0) {
      --scan->flow;
    }
    previous = c;
  }
}

}  // namespace

int XmlNestingDepth(std::string_view text) {
  int depth = 0;
  int max_depth = 0;
  size_t i = 0;
  while (i < text.size()) {
    const size_t lt = text.find('<', i);
    if (lt == std::string_view::npos) {
      break;
    }
    const std::string_view tag = text.substr(lt);
    if (tag.starts_with("<!--")) {
      i = SkipPast(text, lt + 4, "-->");
    } else if (tag.starts_with("<![CDATA[")) {
      i = SkipPast(text, lt + 9, "]]>");
    } else if (tag.starts_with("<?") || tag.starts_with("<!")) {
      i = SkipPast(text, lt + 2, ">");
    } else if (tag.starts_with("</")) {
      depth = std::max(depth - 1, 0);
      i = SkipPast(text, lt + 2, ">");
    } else {
      max_depth = std::max(max_depth, ++depth);
      bool self_closing = false;
      i = SkipStartTag(text, lt, &self_closing);
      depth -= self_closing ? 1 : 0;
    }
  }
  return max_depth;
}

int YamlNestingDepth(std::string_view text) {
  YamlScan scan;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) {
      end = text.size();
    }
    const std::string_view line = text.substr(start, end - start);
    scan.line_colons = 0;
    ScanBlockStart(line, &scan);
    ScanFlow(line, &scan);
    start = end + 1;
  }
  return scan.max_depth;
}

Status CheckStructuredText(std::string_view text, NestedSyntax syntax, const std::string& source) {
  const std::string prefix = source.empty() ? "" : source + ": ";
  if (text.size() > kMaxInputFileBytes) {
    return ParseError("{}{} bytes exceeds the limit of {} bytes ({} MiB)", prefix, text.size(),
                      kMaxInputFileBytes, kMaxInputFileBytes >> 20);
  }
  // The parsers read an in-memory text up to its first NUL (OpenCV's XML
  // parser then reads past the end of what it sees), so a text with one
  // would be parsed as another file; no text file has one.
  if (const size_t nul = text.find('\0'); nul != std::string_view::npos) {
    return ParseError("{}a NUL byte at offset {}: not a text file", prefix, nul);
  }
  const bool xml = syntax == NestedSyntax::kXml;
  const int depth = xml ? XmlNestingDepth(text) : YamlNestingDepth(text);
  if (depth > kMaxNestingDepth) {
    return ParseError("{}nesting depth {} exceeds the limit of {} ({}); refused before parsing",
                      prefix, depth, kMaxNestingDepth,
                      xml ? "XML elements" : "YAML collections, block levels counted twice");
  }
  return Status::Ok();
}

StatusOr<std::string> ReadBoundedTextFile(const std::string& path, std::size_t max_bytes) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > max_bytes) {
    return ParseError("{}: {} bytes exceeds the limit of {} bytes ({} MiB)", path, size, max_bytes,
                      max_bytes >> 20);
  }
  StatusOr<std::string> text = ReadTextFile(path);
  if (text.ok() && text->size() > max_bytes) {  // grew since the size was taken
    return ParseError("{}: {} bytes exceeds the limit of {} bytes ({} MiB)", path, text->size(),
                      max_bytes, max_bytes >> 20);
  }
  return text;
}

}  // namespace vilc
