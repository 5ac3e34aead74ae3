// End-to-end checks of `nsfg table`: the golden tables through the command
// line, its output modes, and refusals with exit status 2.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/common/run_nsfg.h"
#include "tests/common/test_data.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

using testing::FreshTestDir;
using testing::ReadFileText;

namespace fs = std::filesystem;
using testing::CliRun;
using ::testing::HasSubstr;
using testing::Nsfg;

const std::string kRecords = testing::TestData("bench_records");

TEST(TableCli, PrintsTheGoldenMarkdown) {
  const std::string command = std::string(NSFG_BINARY) + " table " + kRecords + " 2>/dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buffer[4096];
  std::size_t n;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) out.append(buffer, n);
  EXPECT_EQ(pclose(pipe), 0);
  EXPECT_EQ(out, ReadFileText(kRecords + "/expected_summary.md"));
}

TEST(TableCli, WritesAllFormatsIntoAFolder) {
  const std::string dir = FreshTestDir("nsfg_table_cli");
  const CliRun r = Nsfg("table " + kRecords + " --format all --out " + dir + "/tables");
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* ext : {"md", "csv", "tex"})
    EXPECT_EQ(ReadFileText(dir + "/tables/summary." + ext),
              ReadFileText(kRecords + "/expected_summary." + ext))
        << ext;
  const CliRun csv = Nsfg("table " + kRecords + " --format csv --out " + dir + "/s.csv");
  ASSERT_EQ(csv.status, 0) << csv.out;
  EXPECT_EQ(ReadFileText(dir + "/s.csv"), ReadFileText(kRecords + "/expected_summary.csv"));
  // An existing folder gets summary.<ext>.
  const CliRun tex = Nsfg("table " + kRecords + " --format latex --out " + dir);
  ASSERT_EQ(tex.status, 0) << tex.out;
  EXPECT_EQ(ReadFileText(dir + "/summary.tex"), ReadFileText(kRecords + "/expected_summary.tex"));
  // No temporary files are left behind.
  for (const auto& e : fs::recursive_directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

TEST(TableCli, DefaultsToDirTablesForAllFormats) {
  const std::string dir = FreshTestDir("nsfg_table_cli");
  fs::copy(kRecords + "/records", dir + "/records");
  const CliRun r = Nsfg("table " + dir + " --format all");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(ReadFileText(dir + "/tables/summary.md"),
            ReadFileText(kRecords + "/expected_summary.md"));
  EXPECT_TRUE(fs::exists(dir + "/tables/summary.csv"));
  EXPECT_TRUE(fs::exists(dir + "/tables/summary.tex"));
}

TEST(TableCli, RefusesBadInputWithStatus2) {
  const std::string dir = FreshTestDir("nsfg_table_cli");
  CliRun r = Nsfg("table " + dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.out, HasSubstr(dir + ": no records/ folder"));
  r = Nsfg("table " + dir + "/nope");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.out, HasSubstr(dir + "/nope: no such directory"));
  fs::create_directories(dir + "/records");
  r = Nsfg("table " + dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.out, HasSubstr("no records (*.json)"));
  std::ofstream(dir + "/records/a.json") << "[1, 2";
  r = Nsfg("table " + dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.out, HasSubstr(dir + "/records/a.json: not valid JSON"));
  r = Nsfg("table " + kRecords + " --format xml");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.out, HasSubstr("--format: expected md, csv, latex or all"));
}

}  // namespace
}  // namespace nsfg
