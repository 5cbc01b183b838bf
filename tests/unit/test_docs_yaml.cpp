// The ```yaml blocks of the documentation are scenarios a user copies: each must load as it
// stands (docs/config.md's full example did not: it named files that did not exist, and pairs of
// materials without coefficients). A block that is deliberately a fragment (a few keys to add to
// a scenario) has the line `<!-- yaml fragment -->` just before its fence and is skipped.
//
// A block is loaded as a file in examples/ would be (its relative paths, an STL mesh or a sphere
// table, count from examples/), padded with blank lines so that the line numbers of an error are
// those of the page.
#include "soydem/config.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace soydem;
namespace fs = std::filesystem;

namespace {

const fs::path kSource = SOYDEM_SOURCE_DIR;
const std::string kFragmentMarker = "<!-- yaml fragment -->";

struct YamlBlock {
  int line = 0;  // of the block's first line in the page (1-based)
  std::string text;
  bool fragment = false;
};

std::string trimmed(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

// The ```yaml blocks of a Markdown page. A fragment marker that does not stand just before a
// ```yaml fence (blank lines between allowed), and an unterminated block, are test failures.
std::vector<YamlBlock> yaml_blocks(std::istream& in, const std::string& page) {
  std::vector<YamlBlock> blocks;
  std::string line;
  int n = 0, marker_line = 0;
  bool in_yaml = false, in_other = false;
  while (std::getline(in, line)) {
    ++n;
    const std::string t = trimmed(line);
    if (in_yaml) {
      if (t == "```") {
        in_yaml = false;
      } else {
        blocks.back().text += line + '\n';
      }
      continue;
    }
    if (in_other) {
      if (t == "```") in_other = false;
      continue;
    }
    if (t == "```yaml") {
      in_yaml = true;
      blocks.push_back({n + 1, std::string(), marker_line > 0});
      marker_line = 0;
      continue;
    }
    if (t.rfind("```", 0) == 0) in_other = true;
    if (marker_line > 0 && !t.empty())
      ADD_FAILURE() << page << ":" << marker_line << ": '" << kFragmentMarker << "' is not followed by a ```yaml block";
    if (t == kFragmentMarker) {
      marker_line = n;
    } else if (!t.empty()) {
      marker_line = 0;
    }
  }
  EXPECT_FALSE(in_yaml) << page << ": a ```yaml block is not closed";
  EXPECT_EQ(marker_line, 0) << page << ":" << marker_line << ": '" << kFragmentMarker << "' at the end of the page";
  return blocks;
}

std::vector<YamlBlock> yaml_blocks(const fs::path& page) {
  std::ifstream in(page);
  EXPECT_TRUE(in) << page;
  return yaml_blocks(in, page.string());
}

// The pages a user reads: docs/*.md, the READMEs, ARCHITECTURE.md.
std::vector<fs::path> pages() {
  std::vector<fs::path> p{kSource / "README.md", kSource / "ARCHITECTURE.md", kSource / "examples" / "README.md"};
  for (const auto& e : fs::directory_iterator(kSource / "docs"))
    if (e.path().extension() == ".md") p.push_back(e.path());
  std::sort(p.begin(), p.end());
  return p;
}

TEST(DocsYaml, EveryCompleteScenarioBlockLoads) {
  int complete = 0;
  for (const fs::path& page : pages()) {
    const std::string rel = fs::relative(page, kSource).string();
    for (const YamlBlock& b : yaml_blocks(page)) {
      if (b.fragment) continue;
      ++complete;
      const std::string name = (kSource / "examples" / page.filename()).string();
      try {
        const Scenario sc = load_scenario_text(std::string(b.line - 1, '\n') + b.text, name);
        EXPECT_TRUE(sc.sim) << rel << ":" << b.line;
      } catch (const std::exception& e) {
        ADD_FAILURE() << rel << ", the ```yaml block at line " << b.line << " does not load (its relative paths count "
                      << "from examples/, its lines from the top of the page; mark a block that is not a whole "
                      << "scenario with " << kFragmentMarker << "): " << e.what();
      }
    }
  }
  EXPECT_GE(complete, 1) << "no complete scenario block found: the test checks nothing";
}

// docs/config.md's example is the reference of every key: it is a complete block, not skipped.
TEST(DocsYaml, TheConfigPageExampleIsChecked) {
  const auto blocks = yaml_blocks(kSource / "docs" / "config.md");
  ASSERT_FALSE(blocks.empty());
  EXPECT_FALSE(blocks.front().fragment);
  EXPECT_NE(blocks.front().text.find("simulation:"), std::string::npos);
  EXPECT_NE(blocks.front().text.find("factories:"), std::string::npos);
}

// The extractor itself: the blocks, their first lines, the marked fragment; a ```yaml line
// inside another fenced block is not a block.
TEST(DocsYaml, TheExtractorFindsTheBlocksAndTheMarkedFragments) {
  std::istringstream page(R"(# Page
```sh
```yaml
```

```yaml
simulation: {duration: 1}
```
<!-- yaml fragment -->

```yaml
outputs: {vtk: 0.1}
```
)");
  const auto blocks = yaml_blocks(page, "page.md");
  ASSERT_EQ(blocks.size(), 2u);
  EXPECT_EQ(blocks[0].line, 7);
  EXPECT_EQ(blocks[0].text, "simulation: {duration: 1}\n");
  EXPECT_FALSE(blocks[0].fragment);
  EXPECT_EQ(blocks[1].line, 12);
  EXPECT_EQ(blocks[1].text, "outputs: {vtk: 0.1}\n");
  EXPECT_TRUE(blocks[1].fragment);
}

}  // namespace
