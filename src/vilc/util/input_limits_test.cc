#include "vilc/util/input_limits.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "vilc/util/deep_text_testing.h"
#include "vilc/util/temp_dir_testing.h"

namespace vilc {
namespace {

using ::testing::HasSubstr;
using testing::Repeat;

TEST(XmlNestingDepth, CountsElementsAsTinyXmlNestsThem) {
  EXPECT_EQ(XmlNestingDepth(""), 0);
  EXPECT_EQ(XmlNestingDepth("<a/>"), 1);
  EXPECT_EQ(XmlNestingDepth("<a><b/><c><d></d></c></a>"), 3);
  // A URDF: robot > joint > origin.
  EXPECT_EQ(XmlNestingDepth("<?xml version=\"1.0\"?>\n<!-- <x><y><z> -->\n<robot name=\"r\">"
                            "<link name=\"a\"/><joint name=\"j\" type=\"fixed\">"
                            "<origin xyz=\"0 0 1\"/></joint></robot>\n"),
            3);
  // Neither quoted '>' and '/>' nor CDATA or a DOCTYPE change the depth.
  EXPECT_EQ(XmlNestingDepth("<a x=\"/>\" y='>'><b><![CDATA[</b></a>]]></b></a>"), 2);
  EXPECT_EQ(XmlNestingDepth("<!DOCTYPE r><r>text/>more<s/></r>"), 2);
  EXPECT_EQ(XmlNestingDepth(Repeat("<a>", 100000) + Repeat("</a>", 100000)), 100000);
  // Stray closing tags do not earn credit for later nesting.
  EXPECT_EQ(XmlNestingDepth(Repeat("</a>", 10) + Repeat("<a>", 5)), 5);
}

TEST(YamlNestingDepth, BoundsBlockAndFlowNesting) {
  EXPECT_EQ(YamlNestingDepth(""), 0);
  // One block level (counted twice) and one colon.
  EXPECT_EQ(YamlNestingDepth("a: 1\nb: 2\n"), 2 + 1);
  EXPECT_EQ(YamlNestingDepth("a:\n  b: [1, [2]]\nc: 3\n"), 2 * 2 + 1 + 2);
  EXPECT_EQ(YamlNestingDepth("- - - x\n"), 2 * 4);
  EXPECT_EQ(YamlNestingDepth("x:\n ---1\n"), 2 * 4);   // OpenCV: two sequences, then -1
  EXPECT_EQ(YamlNestingDepth("a: b: c: d\n"), 2 + 3);  // OpenCV: nested maps
  // Opening brackets count even in comments (OpenCV reads `[a #, [` as two lists).
  EXPECT_EQ(YamlNestingDepth("# [[[[\n\n   \nx: 1 # {{\n"), 2 + 1 + 4 + 2);
  EXPECT_EQ(YamlNestingDepth(Repeat("[", 100000) + Repeat("]", 100000)), 2 + 100000);
}

TEST(YamlNestingDepth, QuotesCannotHideNesting) {
  // The closing brackets inside quotes close nothing.
  EXPECT_EQ(YamlNestingDepth("x: [[[ \"]]]\" [[[ ']]]' [\n"), 2 + 1 + 7);
  // A quote inside a word opens no scalar; an escaped quote ends none.
  EXPECT_EQ(YamlNestingDepth("x: it's [1]\ny: \"a\\\"]]\" [2]\nz: 'b'']]' [3]\n"), 2 + 1 + 1);
  // A quoted scalar runs over lines.
  EXPECT_EQ(YamlNestingDepth("x: [[ \"\n]]\n\" [[\n"), 2 + 4);
}

TEST(CheckStructuredText, NamesTheSourceTheDepthAndTheLimit) {
  EXPECT_TRUE(CheckStructuredText("<robot/>", NestedSyntax::kXml, "r.urdf").ok());
  const Status deep = CheckStructuredText(Repeat("<a>", 65), NestedSyntax::kXml, "r.urdf");
  EXPECT_EQ(deep.code(), StatusCode::kParseError);
  EXPECT_THAT(deep.message(),
              HasSubstr("r.urdf: nesting depth 65 exceeds the limit of 64 (XML elements)"));
  EXPECT_THAT(CheckStructuredText(Repeat("[", 63), NestedSyntax::kYaml, "").message(),
              ::testing::StartsWith("nesting depth 65 exceeds the limit of 64 (YAML"));
  EXPECT_TRUE(CheckStructuredText(Repeat("[", 62), NestedSyntax::kYaml, "c.yaml").ok());
  EXPECT_THAT(
      CheckStructuredText(std::string(kMaxInputFileBytes + 1, ' '), NestedSyntax::kYaml, "c.yaml")
          .message(),
      HasSubstr("c.yaml: 16777217 bytes exceeds the limit of 16777216 bytes (16 MiB)"));
}

// The fuzzer's `<?xml version=\0...`: OpenCV parsed the text up to the NUL
// and read past its end (SEGV).
TEST(CheckStructuredText, RefusesANulByte) {
  using std::string_literals::operator""s;
  EXPECT_EQ(
      CheckStructuredText("<?xml version=\0\0\"1.0\"?>"s, NestedSyntax::kXml, "c.xml").message(),
      "c.xml: a NUL byte at offset 14: not a text file");
  EXPECT_EQ(CheckStructuredText("a: 1\n\0"s, NestedSyntax::kYaml, "").message(),
            "a NUL byte at offset 5: not a text file");
}

TEST(ReadBoundedTextFile, RefusesALargerFileBeforeReadingIt) {
  testing::TempDir temp;
  const std::string path = temp.Write("big.yaml", std::string(2048, 'x'));
  EXPECT_EQ(ReadBoundedTextFile(path, 2048).value().size(), 2048u);
  EXPECT_THAT(ReadBoundedTextFile(path, 1024).status().message(),
              HasSubstr("big.yaml: 2048 bytes exceeds the limit of 1024 bytes"));
  EXPECT_EQ(ReadBoundedTextFile(temp / "none.yaml").status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace vilc
