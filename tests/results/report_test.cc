// The HTML report (results/report.h): the floor comparison's exact
// thresholds, escaping, and the page of tests/data/bench_records plus
// synthetic reference folders (sections, tables, certificates, refusals).
// The page in a real browser: tests/bench/report_cli_test.cc.
#include "results/report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "problems/core.h"
#include "tests/common/test_data.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

namespace fs = std::filesystem;
using testing::FreshTestDir;
using ::testing::HasSubstr;
using ::testing::Not;

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(CompareWithFloor, UsesTheDocumentedThresholds) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // C2ST, floor 0.51, sd 0.01: t = 0.54, close up to 0.5 + 3 * 0.04 = 0.62.
  EXPECT_EQ(CompareWithFloor("c2st", 0.5399, 0.51, 0.01), Closeness::kIndistinguishable);
  EXPECT_EQ(CompareWithFloor("c2st", 0.5401, 0.51, 0.01), Closeness::kClose);
  EXPECT_EQ(CompareWithFloor("c2st", 0.6199, 0.51, 0.01), Closeness::kClose);
  EXPECT_EQ(CompareWithFloor("c2st", 0.6201, 0.51, 0.01), Closeness::kFar);
  // A floor below 0.5 counts as 0.5; unknown sd: sqrt(0.25 / 2000).
  EXPECT_EQ(CompareWithFloor("c2st", 0.5 + 3 * std::sqrt(0.25 / 2000) - 1e-9, 0.45, nan),
            Closeness::kIndistinguishable);
  // MMD², floor -0.0003: s = 0.0003, indistinguishable up to 0.0009, close up to 0.009.
  EXPECT_EQ(CompareWithFloor("mmd2", -0.002, -0.0003, nan), Closeness::kIndistinguishable);
  EXPECT_EQ(CompareWithFloor("mmd2", 0.000899, -0.0003, nan), Closeness::kIndistinguishable);
  EXPECT_EQ(CompareWithFloor("mmd2", 0.000901, -0.0003, nan), Closeness::kClose);
  EXPECT_EQ(CompareWithFloor("mmd2", 0.0091, -0.0003, nan), Closeness::kFar);
  // A floor near 0: s is at least 1e-4.
  EXPECT_EQ(CompareWithFloor("mmd2", 0.0003, 0.0, nan), Closeness::kIndistinguishable);
  // KSD²: the recorded null standard error is the scale.
  EXPECT_EQ(CompareWithFloor("ksd2", 15.99, 10.0, 2.0), Closeness::kIndistinguishable);
  EXPECT_EQ(CompareWithFloor("ksd2", 69.99, 10.0, 2.0), Closeness::kClose);
  EXPECT_EQ(CompareWithFloor("ksd2", 10.1 + 30 * 2.0, 10.0, 2.0), Closeness::kFar);
  EXPECT_EQ(CompareWithFloor("ksd2", 5.0, -40.0, 2.0), Closeness::kIndistinguishable);
  // Association weights: 3 floor + 0.01 and 10 floor + 0.05.
  EXPECT_EQ(CompareWithFloor("association_weight_error", 0.0701, 0.02, nan), Closeness::kClose);
  EXPECT_EQ(CompareWithFloor("association_weight_error", 0.0699, 0.02, nan),
            Closeness::kIndistinguishable);
  EXPECT_EQ(CompareWithFloor("association_weight_error", 0.2499, 0.02, nan), Closeness::kClose);
  EXPECT_EQ(CompareWithFloor("association_weight_error", 0.2501, 0.02, nan), Closeness::kFar);
  // No floor.
  EXPECT_EQ(CompareWithFloor("energy", 0.1, 0.0, nan), Closeness::kNoFloor);
  EXPECT_EQ(CompareWithFloor("mmd2", 0.1, nan, nan), Closeness::kNoFloor);
  EXPECT_STREQ(ClosenessName(Closeness::kClose), "close");
  EXPECT_EQ(FloorField("ksd2"), "ksd2_reference");
  EXPECT_EQ(FloorField("sliced_w2"), "");
}

TEST(HtmlEscape, EscapesMarkupAndQuotes) {
  EXPECT_EQ(HtmlEscape("a<b>&\"c'"), "a&lt;b&gt;&amp;&quot;c&#39;");
}

// bench_records in a temporary folder, with references: one certified, one
// not, one whose build failed.
std::string SuiteWithReferences() {
  const std::string dir = FreshTestDir("nsfg_report");
  fs::copy(testing::TestData("bench_records/records"), dir + "/records");
  auto write = [&](const std::string& path, const nlohmann::json& j) {
    fs::create_directories(fs::path(path).parent_path());
    std::ofstream(path) << j.dump(2);
  };
  const nlohmann::json check = {{"name", "log_evidence_chi2"},
                                {"description", "runs agree <&>"},
                                {"applicable", true},
                                {"passed", true},
                                {"statistic", 0.5},
                                {"comparison", ">"},
                                {"threshold", 0.01}};
  nlohmann::json failing = check;
  failing["name"] = "marginal_ks";
  failing["passed"] = false;
  const std::string good(64, 'a'), bad(64, 'b'), broken(64, 'c');
  write(dir + "/references/" + good + "/certificate.json",
        {{"certified", true},
         {"failed_checks", nlohmann::json::array()},
         {"log_evidence", -2.8},
         {"log_evidence_error", 0.05},
         {"num_runs", 4},
         {"num_samples", 1000},
         {"num_calls", 12345},
         {"wall_seconds", 1.5},
         {"checks", {check}},
         {"runs",
          {{{"seed", 7}, {"sampler", "rwalk"}, {"status", "converged"}, {"log_evidence", -2.7}}}}});
  write(dir + "/references/" + good + "/floors.json",
        {{"mmd2_floor", -0.0003}, {"c2st_floor", 0.5}, {"c2st_floor_binomial_sd", 0.011}});
  write(dir + "/references/" + bad + "/certificate.json",
        {{"certified", false}, {"failed_checks", {"marginal_ks"}}, {"checks", {check, failing}}});
  write(dir + "/references/" + broken + "/failure.json",
        {{"status", "timeout"}, {"error", "killed after 60 s"}});
  return dir;
}

TEST(RenderReportHtml, HasEverySectionTableAndCertificate) {
  const std::string dir = SuiteWithReferences();
  ReportInput in = ReadReportInput(dir);
  ASSERT_EQ(in.references.size(), 3u);
  in.figures.push_back({"figures/bars.png", "bars <caption>", "bars", "", -1});
  in.figures.push_back(
      {"figures/samples_plaza1-ada0.0_s2.png", "samples", "samples", "plaza1-ada0.0", 2});
  in.report_context = {{"version", "0.1.0"}, {"host", "test-host"}};
  const std::string html = RenderReportHtml(in);
  EXPECT_EQ(html, RenderReportHtml(in));  // deterministic
  EXPECT_THAT(html, HasSubstr("<!DOCTYPE html>"));
  for (const char* id : {"summary", "classes", "not-ok", "references", "suite-figures", "problems",
                         "context", "load-errors"})
    EXPECT_THAT(html, HasSubstr(std::string("id=\"") + id + "\"")) << id;
  // Offline: nothing is fetched from elsewhere.
  EXPECT_THAT(html, Not(HasSubstr("http://")));
  EXPECT_THAT(html, Not(HasSubstr("https://")));
  EXPECT_THAT(html, Not(HasSubstr("<link")));
  EXPECT_THAT(html, Not(HasSubstr("<script src")));
  // One sortable class table per (class, parameters, step) of the summary.
  const SummaryTable table = Summarize(in.records);
  std::set<std::tuple<std::string, std::string, int>> groups;
  for (const TableRow& r : table.rows) groups.insert({r.problem_class, r.params, r.step});
  EXPECT_EQ(Count(html, "<table class=\"sortable results\""), static_cast<int>(groups.size()));
  // Every failed, timed-out and unconverged job with its reason.
  const std::string not_ok = html.substr(
      html.find("id=\"not-ok\""), html.find("id=\"references\"") - html.find("id=\"not-ok\""));
  ASSERT_EQ(table.not_ok.size(), 3u);
  for (const SummaryTable::NotOk& r : table.not_ok) {
    EXPECT_THAT(not_ok, HasSubstr(HtmlEscape(r.job_id)));
    EXPECT_THAT(not_ok, HasSubstr(HtmlEscape(r.error)));
  }
  // The MMD² of plaza1-ada0.0 step 1 (0.001349 against the floor -0.000299)
  // is "close" in the class table's cell.
  EXPECT_EQ(CompareWithFloor("mmd2", 0.001349, -0.000299, std::nan("")), Closeness::kClose);
  EXPECT_THAT(html, HasSubstr("class=\"num close\""));
  // Certificates, each with its checks; the failed build with its error.
  EXPECT_EQ(Count(html, "<article class=\"certificate\""), 3);
  EXPECT_THAT(html,
              HasSubstr("data-address=\"" + std::string(64, 'a') + "\" data-status=\"certified\""));
  EXPECT_THAT(html, HasSubstr("data-address=\"" + std::string(64, 'b') +
                              "\" data-status=\"not certified\""));
  EXPECT_THAT(html,
              HasSubstr("data-address=\"" + std::string(64, 'c') + "\" data-status=\"timeout\""));
  EXPECT_THAT(html, HasSubstr("killed after 60 s"));
  EXPECT_EQ(Count(html, "data-check=\"log_evidence_chi2\""), 2);
  EXPECT_EQ(Count(html, "data-check=\"marginal_ks\""), 1);
  EXPECT_THAT(html, HasSubstr("runs agree &lt;&amp;&gt;"));
  EXPECT_THAT(html, HasSubstr("12345 likelihood calls"));
  // Figures: the suite-wide one in #suite-figures, the problem's in its step.
  const std::size_t suite_figures = html.find("id=\"suite-figures\"");
  const std::size_t problems = html.find("id=\"problems\"");
  EXPECT_GT(html.find("src=\"figures/bars.png\""), suite_figures);
  EXPECT_LT(html.find("src=\"figures/bars.png\""), problems);
  const std::size_t step = html.find("id=\"problem-plaza1-ada0-0-s2\"");
  ASSERT_NE(step, std::string::npos);
  EXPECT_GT(html.find("src=\"figures/samples_plaza1-ada0.0_s2.png\""), step);
  EXPECT_THAT(html, HasSubstr("bars &lt;caption&gt;"));
  EXPECT_THAT(html, HasSubstr("test-host"));
}

TEST(ReadReportInput, NamesABrokenCertificate) {
  const std::string dir = SuiteWithReferences();
  std::ofstream(dir + "/references/" + std::string(64, 'b') + "/certificate.json")
      << "{\"certified\": ";
  try {
    ReadReportInput(dir);
    ADD_FAILURE() << "accepted a broken certificate.json";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(std::string(64, 'b') + "/certificate.json: not valid JSON"));
  }
}

}  // namespace
}  // namespace nsfg
