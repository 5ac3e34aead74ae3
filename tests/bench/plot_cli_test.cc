// End-to-end checks of `nsfg plot`: a tiny suite directory is built with the
// nsfg program itself (generate, then solve with nsfg / map-laplace / smc
// into DIR/jobs/<job_id>, records written here per bench/RECORDS.md), plotted
// with the real gnuplot, and every PNG is decoded (tests/common/png.h):
// signature, the requested size, and real drawing (many distinct colours,
// a visible share of non-background pixels). Skipped, with the reason, when
// gnuplot is not installed.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/common/png.h"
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

bool HaveGnuplot() { return std::system("command -v gnuplot >/dev/null 2>&1") == 0; }

#define REQUIRE_GNUPLOT()                                                                    \
  do {                                                                                       \
    if (!HaveGnuplot()) GTEST_SKIP() << "gnuplot not on PATH (apt-get install gnuplot-nox)"; \
  } while (0)

// Solves one job into DIR/jobs/<job_id> and writes its record.
void Job(const std::string& dir, const std::string& problem_id, const std::string& cls, int step,
         const std::string& solver, const std::string& solve_args, int index, double rmse) {
  const std::string step_name = step < 0 ? "all" : std::to_string(step);
  const std::string job_id = problem_id + "." + step_name + "." + solver + ".r0";
  const std::string job_dir = "jobs/" + job_id;
  const CliRun r = Nsfg("solve " + dir + "/problems/" + problem_id + ".fg --solver " + solver +
                        (step < 0 ? "" : " --step " + std::to_string(step)) + " --seed 3 --quiet " +
                        solve_args + " --out " + dir + "/" + job_dir);
  ASSERT_EQ(r.status, 0) << r.out;
  const nlohmann::json result =
      nlohmann::json::parse(ReadFileText(dir + "/" + job_dir + "/result.json"));
  const nlohmann::json& s = result["statistics"];
  const std::string reference = problem_id + "." + step_name + ".nsfg.r0";
  nlohmann::json record = {
      {"schema", "nsfg.bench.record/1"},
      {"context", {{"host", "test"}}},
      {"suite", "plot-test"},
      {"job_id", job_id},
      {"job_index", index},
      {"problem",
       {{"id", problem_id},
        {"class", cls},
        {"source", "generated"},
        {"generator", {{"kind", cls}, {"seed", 1}, {"params", nlohmann::json::object()}}},
        {"file", "problems/" + problem_id + ".fg"},
        {"step", step < 0 ? nlohmann::json(nullptr) : nlohmann::json(step)},
        {"dimension", s["dimension"]},
        {"num_variables", result["problem"]["num_variables"]},
        {"num_factors", result["problem"]["num_factors"]}}},
      {"solver", {{"label", solver}, {"name", solver}, {"options", nlohmann::json::object()}}},
      {"repetition", 0},
      {"seed", 3},
      {"threads", 1},
      {"status", "ok"},
      {"error", ""},
      {"time_limit_seconds", 600},
      {"wall_seconds", s["wall_seconds"].get<double>() + 0.01},
      {"statistics",
       {{"solver_status", s["status"]},
        {"solve_seconds", s["wall_seconds"]},
        {"log_evidence", s["log_evidence"]},
        {"log_evidence_error", s["log_evidence_error"]},
        {"num_samples", s["num_samples"]},
        {"num_calls", s["num_calls"]},
        {"num_iterations", s["num_iterations"]},
        {"efficiency", s["efficiency"]},
        {"ess", nullptr},
        {"rhat_max", nullptr},
        {"divergences", nullptr}}},
      {"metrics",
       {{"truth",
         {{"rmse", rmse},
          {"heading_error", nullptr},
          {"per_variable", nlohmann::json::object()},
          {"nees", nullptr}}},
        {"reference", solver == "nsfg"
                          ? nlohmann::json(nullptr)
                          : nlohmann::json({{"job_id", reference}, {"mmd2", 0.01 * index}})}}},
      {"artifacts", {{"job_dir", job_dir}}}};
  std::ofstream(dir + "/records/" + job_id + ".json") << record.dump(2) << "\n";
}

// The suite: range-only (14-D, 4 steps) solved at steps 2 and 3 by nsfg,
// map-laplace and smc; a pose graph solved whole by nsfg and map-laplace.
void MakeSuite(const std::string& dir) {
  fs::create_directories(dir + "/problems");
  fs::create_directories(dir + "/records");
  CliRun g = Nsfg("generate range-only --seed 1 --out " + dir + "/problems/range-only-s01.fg");
  ASSERT_EQ(g.status, 0) << g.out;
  g = Nsfg("generate pose-graph --seed 1 --out " + dir + "/problems/pose-graph-s01.fg");
  ASSERT_EQ(g.status, 0) << g.out;
  int index = 0;
  for (int step : {2, 3}) {
    Job(dir, "range-only-s01", "range-only", step, "nsfg", "--nlive 200", index++, 0.6);
    Job(dir, "range-only-s01", "range-only", step, "map-laplace", "", index++, 1.8);
    Job(dir, "range-only-s01", "range-only", step, "smc", "--num-particles 400", index++, 0.9);
  }
  Job(dir, "pose-graph-s01", "pose-graph", -1, "nsfg", "--nlive 100 --dlogz 0.5", index++, 0.2);
  Job(dir, "pose-graph-s01", "pose-graph", -1, "map-laplace", "", index++, 0.25);
}

// Sample plots trim their height to the panels (at most `height`).
void ExpectRealPng(const std::string& path, int width, int height) {
  SCOPED_TRACE(path);
  ASSERT_TRUE(fs::is_regular_file(path));
  const testing::PngImage png = testing::ReadPng(path);
  ASSERT_EQ(png.error, "");
  EXPECT_EQ(png.width, width);
  if (fs::path(path).filename().string().rfind("samples_", 0) == 0) {
    EXPECT_LE(png.height, height);
    EXPECT_GE(png.height, 100);
  } else {
    EXPECT_EQ(png.height, height);
  }
  // Text, axes, anti-aliased lines and coloured series give hundreds of
  // colours; a blank or single-colour image has 1 or 2.
  EXPECT_GT(png.DistinctColours(), 20);
  EXPECT_GT(png.NonBackgroundFraction(), 0.01);
}

TEST(PlotCli, DrawsEveryPlotOfASolvedSuite) {
  REQUIRE_GNUPLOT();
  const std::string dir = FreshTestDir("nsfg_plot_cli");
  MakeSuite(dir);
  if (HasFatalFailure()) return;
  const CliRun r = Nsfg("plot " + dir + " --size 640,480 --max-points 300");
  ASSERT_EQ(r.status, 0) << r.out;
  const std::vector<std::string> expected = {
      "samples_range-only-s01_s2.png",       "samples_range-only-s01_s3.png",
      "samples_pose-graph-s01_sall.png",     "runtime_vs_dimension.png",
      "runtime_vs_dimension_range-only.png", "bars.png",
      "nsrun_range-only-s01.3.nsfg.r0.png",  "nsrun_pose-graph-s01.all.nsfg.r0.png"};
  const std::string index = ReadFileText(dir + "/plots/index.md");
  for (const std::string& png : expected) {
    ExpectRealPng(dir + "/plots/" + png, 640, 480);
    EXPECT_THAT(index, HasSubstr("- [" + png + "](" + png + "): ")) << png;
    const std::string script = png.substr(0, png.size() - 4) + ".gp";
    EXPECT_TRUE(fs::exists(dir + "/plots/" + script)) << script;
  }
  std::vector<std::string> pngs;
  for (const auto& e : fs::directory_iterator(dir + "/plots")) {
    EXPECT_NE(e.path().extension(), ".tmp") << e.path();
    if (e.path().extension() == ".png") pngs.push_back(e.path().filename().string());
  }
  EXPECT_EQ(pngs.size(), expected.size());
  // The sample data are a seeded subset of --max-points rows per variable:
  // the 14-D step-3 panel of nsfg has 5 variables x 300 points.
  const std::string data = ReadFileText(dir + "/plots/samples_range-only-s01_s3_nsfg.dat");
  int rows = 0;
  for (std::istringstream in(data); !in.eof();) {
    std::string line;
    std::getline(in, line);
    if (!line.empty() && line[0] != '#') ++rows;
  }
  EXPECT_EQ(rows, 5 * 300);
  // The same seed draws the same subset.
  const CliRun again =
      Nsfg("plot " + dir + " --size 640,480 --max-points 300 --out " + dir + "/again");
  ASSERT_EQ(again.status, 0) << again.out;
  EXPECT_EQ(ReadFileText(dir + "/again/samples_range-only-s01_s3_nsfg.dat"), data);
  // The run plot's posterior mass: weights scaled to a maximum of 1, and a
  // cumulative mass rising to 1.
  double max_weight = 0.0, last_mass = 0.0;
  for (std::istringstream in(ReadFileText(dir + "/plots/nsrun_range-only-s01.3.nsfg.r0.dat"));
       !in.eof();) {
    std::string line;
    std::getline(in, line);
    if (line.empty() || line[0] == '#') continue;
    double log_x, log_l, weight, mass;
    std::istringstream(line) >> log_x >> log_l >> weight >> mass;
    max_weight = std::max(max_weight, weight);
    EXPECT_GE(mass, last_mass - 1e-12);
    last_mass = mass;
  }
  EXPECT_DOUBLE_EQ(max_weight, 1.0);
  EXPECT_NEAR(last_mass, 1.0, 1e-9);
  // The caps: one sample plot, one step per problem (its last).
  const CliRun capped = Nsfg("plot " + dir +
                             " --size 640,480 --max-sample-plots 1 --max-steps 1 "
                             "--out " +
                             dir + "/capped");
  ASSERT_EQ(capped.status, 0) << capped.out;
  EXPECT_TRUE(fs::exists(dir + "/capped/samples_range-only-s01_s3.png"));
  EXPECT_FALSE(fs::exists(dir + "/capped/samples_range-only-s01_s2.png"));
  EXPECT_FALSE(fs::exists(dir + "/capped/samples_pose-graph-s01_sall.png"));
  // The measurements on the ground truth at step 3: 3 odometry lines (two
  // points each) and 4 ranges (one per pose to L0) as full circles (72
  // segments, closed) of one radius each.
  std::map<std::string, std::vector<std::vector<Eigen::Vector2d>>> drawn;
  {
    std::istringstream in(ReadFileText(dir + "/plots/samples_range-only-s01_s3_edges.dat"));
    std::string section;
    std::vector<Eigen::Vector2d> line;
    for (std::string text; std::getline(in, text);) {
      if (text.rfind("# ", 0) == 0) {
        section = text.substr(2);
      } else if (text.empty()) {
        if (!line.empty()) drawn[section].push_back(line);
        line.clear();
      } else {
        double x, y;
        std::istringstream(text) >> x >> y;
        line.emplace_back(x, y);
      }
    }
    if (!line.empty()) drawn[section].push_back(line);
  }
  ASSERT_EQ(drawn["odometry"].size(), 3u);
  for (const auto& l : drawn["odometry"]) EXPECT_EQ(l.size(), 2u);
  const auto& circles = drawn["range: circle of the measured radius"];
  ASSERT_EQ(circles.size(), 4u);
  for (const auto& c : circles) {
    ASSERT_EQ(c.size(), 73u);
    EXPECT_NEAR((c.front() - c.back()).norm(), 0.0, 1e-9);
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (int i = 0; i < 72; ++i) centre += c[i] / 72.0;
    const double radius = (c[0] - centre).norm();
    EXPECT_GT(radius, 1.0);
    for (const auto& p : c) EXPECT_NEAR((p - centre).norm(), radius, 1e-6 * radius);
  }
  EXPECT_THAT(ReadFileText(dir + "/plots/samples_range-only-s01_s3.gp"),
              HasSubstr("title 'range: circle of the measured radius'"));
  // Every panel of a sample plot shares one x and y range.
  const std::string gp = ReadFileText(dir + "/plots/samples_range-only-s01_s3.gp");
  std::size_t xranges = 0;
  for (std::size_t p = gp.find("set xrange"); p != std::string::npos;
       p = gp.find("set xrange", p + 1))
    ++xranges;
  EXPECT_EQ(xranges, 2u);  // once for the panels, once for the legend strip
}

// `nsfg plot` removes the plots of an older run (by name: only its own
// kinds) and keeps other files.
TEST(PlotCli, RemovesThePlotsItNoLongerWrites) {
  REQUIRE_GNUPLOT();
  const std::string dir = FreshTestDir("nsfg_plot_cli");
  fs::create_directories(dir + "/p");
  for (const char* stale :
       {"samples_gone_s3.png", "samples_gone_s3.gp", "nsrun_gone.dat", "bars_old.dat"})
    std::ofstream(dir + "/p/" + stale) << "stale";
  std::ofstream(dir + "/p/my_notes.png") << "keep";
  const CliRun r =
      Nsfg("plot " + testing::TestData("bench_records") + " --size 640,480 --out " + dir + "/p");
  ASSERT_EQ(r.status, 0) << r.out;
  for (const char* stale :
       {"samples_gone_s3.png", "samples_gone_s3.gp", "nsrun_gone.dat", "bars_old.dat"})
    EXPECT_FALSE(fs::exists(dir + "/p/" + stale)) << stale;
  EXPECT_TRUE(fs::exists(dir + "/p/my_notes.png"));
  EXPECT_TRUE(fs::exists(dir + "/p/bars.png"));
  EXPECT_TRUE(fs::exists(dir + "/p/bars_rmse.dat"));
}

// Records alone (no job folders): the summary plots are still drawn, the
// sample and run plots are left out with a warning naming the missing file.
TEST(PlotCli, DrawsSummaryPlotsFromRecordsAlone) {
  REQUIRE_GNUPLOT();
  const std::string dir = FreshTestDir("nsfg_plot_cli");
  const CliRun r =
      Nsfg("plot " + testing::TestData("bench_records") + " --size 800,600 --out " + dir);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_THAT(r.out, HasSubstr("samples.npy: missing"));
  for (const char* png :
       {"runtime_vs_dimension.png", "runtime_vs_dimension_plaza1.png", "bars.png"})
    ExpectRealPng(dir + "/" + png, 800, 600);
}

// The PNG check itself: a blank image (written here with zlib) has one
// colour and no foreground, so ExpectRealPng would reject it; a file that
// is not a PNG is refused.
TEST(PngCheck, TellsABlankImageFromADrawing) {
  const std::string dir = FreshTestDir("nsfg_plot_cli");
  const int w = 64, h = 32;
  auto chunk = [](const std::string& type, const std::string& data) {
    std::string out;
    for (int shift : {24, 16, 8, 0}) out += static_cast<char>((data.size() >> shift) & 0xFF);
    const std::string body = type + data;
    out += body;
    const uLong crc = crc32(0, reinterpret_cast<const Bytef*>(body.data()), body.size());
    for (int shift : {24, 16, 8, 0}) out += static_cast<char>((crc >> shift) & 0xFF);
    return out;
  };
  auto write_png = [&](const std::string& path, bool dot) {
    std::string raw;
    for (int y = 0; y < h; ++y) {
      raw += '\0';  // filter: none
      for (int x = 0; x < w; ++x)
        raw += (dot && x == 5 && y == 7) ? std::string("\x10\x20\x30", 3) : std::string(3, '\xFF');
    }
    std::string packed(compressBound(raw.size()), '\0');
    uLongf size = packed.size();
    ASSERT_EQ(compress(reinterpret_cast<Bytef*>(packed.data()), &size,
                       reinterpret_cast<const Bytef*>(raw.data()), raw.size()),
              Z_OK);
    packed.resize(size);
    const std::string ihdr = std::string("\0\0\0\x40\0\0\0\x20\x08\x02\0\0\0", 13);
    std::ofstream(path, std::ios::binary)
        << std::string("\x89PNG\r\n\x1a\n", 8) << chunk("IHDR", ihdr) << chunk("IDAT", packed)
        << chunk("IEND", "");
  };
  write_png(dir + "/blank.png", false);
  write_png(dir + "/dot.png", true);
  const testing::PngImage blank = testing::ReadPng(dir + "/blank.png");
  ASSERT_EQ(blank.error, "");
  EXPECT_EQ(blank.width, w);
  EXPECT_EQ(blank.height, h);
  EXPECT_EQ(blank.DistinctColours(), 1);
  EXPECT_EQ(blank.NonBackgroundFraction(), 0.0);
  const testing::PngImage dot = testing::ReadPng(dir + "/dot.png");
  ASSERT_EQ(dot.error, "");
  EXPECT_EQ(dot.DistinctColours(), 2);
  EXPECT_EQ(dot.pixels[7 * w + 5], 0x102030FFu);
  std::ofstream(dir + "/text.png") << "not a png";
  EXPECT_THAT(testing::ReadPng(dir + "/text.png").error, HasSubstr("no PNG signature"));
}

TEST(PlotCli, RefusesBadInputWithStatus2) {
  const std::string dir = FreshTestDir("nsfg_plot_cli");
  CliRun r = Nsfg("plot " + dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.out, HasSubstr(dir + ": no records/ folder"));
  fs::create_directories(dir + "/records");
  r = Nsfg("plot " + dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.out, HasSubstr("no records (*.json)"));
  std::ofstream(dir + "/records/bad.json") << "{\"schema\": 3}";
  r = Nsfg("plot " + dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.out,
              HasSubstr(dir + "/records/bad.json: field /schema: expected a non-empty string"));
  r = Nsfg("plot " + testing::TestData("bench_records") + " --size 10,10 --out " + dir + "/p");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.out, HasSubstr("--size"));
}

TEST(PlotCli, NamesTheDebianPackageWhenGnuplotIsMissing) {
  const std::string dir = FreshTestDir("nsfg_plot_cli");
  const std::string command = "env PATH=" + dir + "/empty-path " + std::string(NSFG_BINARY) +
                              " plot " + testing::TestData("bench_records") + " --out " + dir +
                              "/p 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buffer[4096];
  std::size_t n;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) out.append(buffer, n);
  const int status = pclose(pipe);
  EXPECT_EQ(WEXITSTATUS(status), 2) << out;
  EXPECT_THAT(out, HasSubstr("gnuplot: not found on PATH"));
  EXPECT_THAT(out, HasSubstr("apt-get install gnuplot-nox"));
  EXPECT_FALSE(fs::exists(dir + "/p"));  // nothing written
}

TEST(PlotCli, ReportsAFailingGnuplot) {
  const std::string dir = FreshTestDir("nsfg_plot_cli");
  const std::string fake = dir + "/fake-gnuplot";
  std::ofstream(fake) << "#!/bin/sh\necho \"line 3: undefined variable: foo\" >&2\nexit 1\n";
  fs::permissions(fake, fs::perms::owner_all);
  const CliRun r = Nsfg("plot " + testing::TestData("bench_records") + " --gnuplot " + fake +
                        " --out " + dir + "/p");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.out, HasSubstr(".gp: gnuplot (" + fake +
                               ") failed with exit status 1: line 3: "
                               "undefined variable: foo"));
}

}  // namespace
}  // namespace nsfg
