// `nsfg report` end to end, in a real browser: a tiny suite (range-only,
// an ambiguous-association problem, and a sensor network whose nsfg job
// is starved of calls (max_calls 300: unconverged)) is run with `nsfg bench`, reported with the
// real gnuplot, and the page is opened in headless Chromium (Debian's `chromium`): the dumped DOM
// must hold the tables, every figure and every certificate, the page's
// script must have run and found every image decoded and no resource
// failed, sorting by a URL parameter must reorder a table, and a screenshot
// must be a real drawing showing the legend's colours. The browser part is
// skipped, with the reason, when chromium (or gnuplot) is not installed.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>

#include "tests/common/png.h"
#include "tests/common/run_nsfg.h"
#include "tests/common/test_files.h"

namespace nsfg {
namespace {

namespace fs = std::filesystem;
using testing::CliRun;
using testing::FreshTestDir;
using ::testing::HasSubstr;
using testing::Nsfg;
using testing::ReadFileText;

const char* kSuite = R"({
  "schema": "nsfg.bench.suite/1", "name": "report-test", "seed": 5, "time_limit_seconds": 120,
  "reference_options": {"nlive": 150, "dlogz": 0.2},
  "solvers": {"nsfg": {"options": {"nlive": 80, "dlogz": 0.3}},
              "map-laplace": {"options": {"map_laplace": {"num_samples": 300}}}},
  "problems": [
    {"class": "range-only", "generator": {"kind": "range-only", "seed": 1, "params": {"num_poses": 2}}},
    {"class": "ambiguous-association",
     "generator": {"kind": "ambiguous-range", "seed": 0, "params": {"num_poses": 3}}},
    {"class": "sensor-network", "generator": {"kind": "sensor-network", "seed": 0, "params": {}},
     "reference": "", "solvers": ["nsfg"], "options": {"nsfg": {"max_calls": 300}}}
  ]})";

// The full path of `program` on PATH, or "".
std::string FindProgram(const std::string& program) {
  FILE* pipe = popen(("command -v " + program + " 2>/dev/null").c_str(), "r");
  if (!pipe) return "";
  char buffer[4096];
  std::string out;
  std::size_t n;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) out.append(buffer, n);
  pclose(pipe);
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return out;
}

// Chromium's program: $NSFG_CHROMIUM, else chromium on PATH.
std::string Chromium() {
  const char* env = std::getenv("NSFG_CHROMIUM");
  if (env && *env) return FindProgram(env);
  for (const char* name : {"chromium", "chromium-browser"})
    if (const std::string p = FindProgram(name); !p.empty()) return p;
  return "";
}

// Runs chromium headless (its own profile folder: tests run in parallel)
// and returns its stdout; stderr goes to `log`.
std::string RunChromium(const std::string& chromium, const std::string& dir,
                        const std::string& args, const std::string& log, int* status) {
  const std::string command = chromium +
                              " --headless --no-sandbox --disable-gpu --hide-scrollbars "
                              "--no-first-run --disable-extensions --user-data-dir=" +
                              dir + "/chromium-profile " + args + " 2>" + log;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return "";
  std::string out;
  char buffer[65536];
  std::size_t n;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) out.append(buffer, n);
  const int s = pclose(pipe);
  *status = WIFEXITED(s) ? WEXITSTATUS(s) : -1;
  return out;
}

std::set<std::string> FilesWithExtension(const std::string& dir, const std::string& ext) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ext) out.insert(e.path().filename().string());
  return out;
}

// The text of the element starting at `open` (e.g. `<article ... id="x"`)
// up to its closing tag (no nesting of the same tag inside).
std::string Element(const std::string& html, std::size_t open, const std::string& tag) {
  const std::size_t end = html.find("</" + tag + ">", open);
  return end == std::string::npos ? "" : html.substr(open, end - open);
}

TEST(ReportCli, RendersTheSuiteInABrowser) {
  if (FindProgram("gnuplot").empty())
    GTEST_SKIP() << "gnuplot not on PATH (apt-get install gnuplot-nox)";
  const std::string dir = FreshTestDir("nsfg_report_cli");
  std::ofstream(dir + "/suite.json.in") << kSuite;
  const std::string suite = dir + "/suite";
  CliRun r = Nsfg("bench " + dir + "/suite.json.in --out " + suite + " --threads 2 --quiet");
  ASSERT_EQ(r.status, 0) << r.out;

  // A stale plot of an older run and a file of the user's in figures/.
  fs::create_directories(suite + "/report/figures");
  std::ofstream(suite + "/report/figures/samples_old-problem_s9.png") << "old";
  std::ofstream(suite + "/report/figures/samples_old-problem_s9_edges.dat") << "old";
  std::ofstream(suite + "/report/figures/notes.txt") << "mine";
  r = Nsfg("report " + suite + " --size 800,600 --max-points 300");
  ASSERT_EQ(r.status, 0) << r.out;
  const std::string index = suite + "/report/index.html";
  EXPECT_THAT(r.out, HasSubstr("wrote " + index));
  const std::string figures = suite + "/report/figures";
  EXPECT_FALSE(fs::exists(figures + "/samples_old-problem_s9.png"));
  EXPECT_FALSE(fs::exists(figures + "/samples_old-problem_s9_edges.dat"));
  EXPECT_TRUE(fs::exists(figures + "/notes.txt"));

  // Every figure kind, each PNG on the page.
  const std::set<std::string> pngs = FilesWithExtension(figures, ".png");
  for (const char* png :
       {"samples_range-only-s01_s1.png", "corner_range-only-s01_s1.png",
        "samples_ambiguous-association-s00_s2.png", "corner_ambiguous-association-s00_s2.png",
        "association_ambiguous-association-s00_s2.png", "nsrun_range-only-s01.1.nsfg.r0.png",
        "nsrun_ambiguous-association-s00.2.nsfg.r0.png", "runtime_vs_dimension.png", "bars.png"})
    EXPECT_TRUE(pngs.count(png)) << png;
  const std::string html = ReadFileText(index);
  for (const std::string& png : pngs)
    EXPECT_THAT(html, HasSubstr("src=\"figures/" + png + "\"")) << png;

  // The same records give the same figures (data and scripts) and page.
  r = Nsfg("report " + suite + " --out " + suite + "/report2 --size 800,600 --max-points 300");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(FilesWithExtension(suite + "/report2/figures", ".png"), pngs);
  for (const char* ext : {".dat", ".gp"})
    for (const std::string& f : FilesWithExtension(figures, ext))
      EXPECT_EQ(ReadFileText(suite + "/report2/figures/" + f), ReadFileText(figures + "/" + f))
          << f;
  const std::string own_context = "<h3>This report</h3>";
  const std::string html2 = ReadFileText(suite + "/report2/index.html");
  EXPECT_EQ(html2.substr(0, html2.find(own_context)), html.substr(0, html.find(own_context)));

  const std::string chromium = Chromium();
  if (chromium.empty())
    GTEST_SKIP()
        << "chromium not on PATH (apt-get install chromium): the page was not opened in a browser";

  // The DOM after the page's script ran (and the images loaded).
  int status = -1;
  const std::string url = "file://" + fs::absolute(index).string();
  const std::string dom =
      RunChromium(chromium, dir, "--virtual-time-budget=10000 --dump-dom " + url,
                  dir + "/chromium-dom.log", &status);
  ASSERT_EQ(status, 0) << ReadFileText(dir + "/chromium-dom.log");
  std::smatch body;
  ASSERT_TRUE(std::regex_search(dom, body, std::regex("<body[^>]*>"))) << dom.substr(0, 2000);
  const std::string body_tag = body.str();
  EXPECT_THAT(body_tag, HasSubstr("data-script=\"ran\""));
  EXPECT_THAT(body_tag, HasSubstr("data-images-failed=\"0\""));
  EXPECT_THAT(body_tag, HasSubstr("data-images-loaded=\"" + std::to_string(pngs.size()) + "\""));
  EXPECT_THAT(dom, HasSubstr("<ul id=\"load-errors\"></ul>"));  // no resource failed
  // Tables: the summary, one per class (and step), the failed job with its reason.
  EXPECT_THAT(dom, HasSubstr("id=\"summary-table\""));
  for (const char* cls : {"range-only", "ambiguous-association", "sensor-network"})
    EXPECT_THAT(dom, HasSubstr("data-class=\"" + std::string(cls) + "\"")) << cls;
  int class_tables = 0;
  for (std::size_t p = dom.find("class=\"sortable results\""); p != std::string::npos;
       p = dom.find("class=\"sortable results\"", p + 1))
    ++class_tables;
  EXPECT_EQ(class_tables, 3);
  const std::size_t not_ok = dom.find("id=\"not-ok-table\"");
  ASSERT_NE(not_ok, std::string::npos);
  EXPECT_THAT(Element(dom, not_ok, "table"), HasSubstr("sensor-network-s00.0.nsfg.r0"));
  EXPECT_THAT(Element(dom, not_ok, "table"), HasSubstr("max_calls"));
  // Every figure, as an <img> with its caption.
  for (const std::string& png : pngs)
    EXPECT_THAT(dom, HasSubstr("src=\"figures/" + png + "\"")) << png;
  // Every certificate with every one of its checks.
  int certificates = 0;
  for (const auto& e : fs::directory_iterator(suite + "/references")) {
    const std::string address = e.path().filename().string();
    ASSERT_TRUE(fs::exists(e.path() / "certificate.json")) << address;
    ++certificates;
    const nlohmann::json cert =
        nlohmann::json::parse(ReadFileText((e.path() / "certificate.json").string()));
    const std::size_t at = dom.find("data-address=\"" + address + "\"");
    ASSERT_NE(at, std::string::npos) << address;
    const std::string article = Element(dom, at, "article");
    EXPECT_THAT(article,
                HasSubstr(cert["certified"].get<bool>() ? "data-status=\"certified\""
                                                        : "data-status=\"not certified\""));
    for (const nlohmann::json& check : cert["checks"])
      EXPECT_THAT(article, HasSubstr("data-check=\"" + check["name"].get<std::string>() + "\""))
          << address << " " << check["name"];
  }
  EXPECT_EQ(certificates, 2);  // range-only and ambiguous-association

  // Sorting in the browser: the range-only table by solver, descending.
  const std::string sorted =
      RunChromium(chromium, dir,
                  "--virtual-time-budget=5000 --dump-dom '" + url + "?sort=class-table-0:0:desc'",
                  dir + "/chromium-sort.log", &status);
  ASSERT_EQ(status, 0) << ReadFileText(dir + "/chromium-sort.log");
  const std::size_t table = sorted.find("id=\"class-table-0\"");
  ASSERT_NE(table, std::string::npos);
  const std::string first_table = Element(sorted, table, "table");
  EXPECT_THAT(first_table, HasSubstr("data-sorted=\"0:desc\""));
  const std::size_t nsfg = first_table.find("<td>nsfg</td>");
  const std::size_t laplace = first_table.find("<td>map-laplace</td>");
  ASSERT_NE(nsfg, std::string::npos);
  ASSERT_NE(laplace, std::string::npos);
  EXPECT_LT(nsfg, laplace);  // "nsfg" > "map-laplace": first when descending
  // The unsorted page lists them in suite order (nsfg first too), so also
  // sort ascending and expect the other order.
  const std::string ascending = RunChromium(
      chromium, dir, "--virtual-time-budget=5000 --dump-dom '" + url + "?sort=class-table-0:0'",
      dir + "/chromium-sort2.log", &status);
  const std::string asc_table = Element(ascending, ascending.find("id=\"class-table-0\""), "table");
  EXPECT_LT(asc_table.find("<td>map-laplace</td>"), asc_table.find("<td>nsfg</td>"));

  // A screenshot: a real drawing with the legend's three colours.
  const std::string shot = dir + "/screenshot.png";
  RunChromium(chromium, dir, "--window-size=1280,1400 --screenshot=" + shot + " " + url,
              dir + "/chromium-shot.log", &status);
  ASSERT_EQ(status, 0) << ReadFileText(dir + "/chromium-shot.log");
  const testing::PngImage png = testing::ReadPng(shot);
  ASSERT_EQ(png.error, "");
  EXPECT_EQ(png.width, 1280);
  EXPECT_EQ(png.height, 1400);
  EXPECT_GT(png.DistinctColours(), 50);
  EXPECT_GT(png.NonBackgroundFraction(), 0.03);
  auto has_colour = [&](std::uint32_t rgb) {
    for (std::uint32_t p : png.pixels) {
      const int dr = int(p >> 24) - int(rgb >> 16),
                dg = int((p >> 16) & 0xFF) - int((rgb >> 8) & 0xFF),
                db = int((p >> 8) & 0xFF) - int(rgb & 0xFF);
      if (std::abs(dr) <= 3 && std::abs(dg) <= 3 && std::abs(db) <= 3) return true;
    }
    return false;
  };
  EXPECT_TRUE(has_colour(0xd8f0d8)) << "indistinguishable";
  EXPECT_TRUE(has_colour(0xfbe7b5)) << "close";
  EXPECT_TRUE(has_colour(0xf6c6c0)) << "far";
}

TEST(ReportCli, RefusesBadInputWithStatus2) {
  const std::string dir = FreshTestDir("nsfg_report_cli");
  CliRun r = Nsfg("report " + dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.out, HasSubstr(dir + ": no records/ folder"));
  EXPECT_FALSE(fs::exists(dir + "/report"));
  const std::string anchors = dir + "/anchors.json";
  std::ofstream(anchors) << R"({"anchors": [{"label": "x", "points": [[14, -1]]}]})";
  r = Nsfg("report " + std::string(NSFG_TEST_DATA) + "/bench_records --out " + dir +
           "/r --anchors " + anchors);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.out, HasSubstr(anchors + ": anchors[0].points[0]: expected [dimension, seconds]"));
}

}  // namespace
}  // namespace nsfg
