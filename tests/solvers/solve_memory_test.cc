// Issue 12, item 6: `nsfg solve` refuses, before allocating anything, a run
// whose memory estimate (bench/solve_memory.h) exceeds the available
// memory, naming the option to lower.
#include "bench/solve_memory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>

#include "tests/common/run_nsfg.h"
#include "tests/common/test_files.h"

namespace nsfg::cli {
namespace {

TEST(SolveMemory, EstimateFollowsTheDocumentedFormula) {
  SolverOptions o;
  o.nested.nlive = 1000;
  EXPECT_DOUBLE_EQ(EstimateSolveMemory(o, 14).bytes, 1000.0 * 14 * 8 * 4 + 50000.0 * 17 * 8 * 3);
  o.nested.max_iterations = 7;
  EXPECT_DOUBLE_EQ(EstimateSolveMemory(o, 14).bytes, 1000.0 * 14 * 8 * 4 + 7.0 * 17 * 8 * 3);
  o.solver = "nuts";
  EXPECT_DOUBLE_EQ(EstimateSolveMemory(o, 10).bytes, 4.0 * 2500 * 10 * 8 * 2);
  EXPECT_EQ(EstimateSolveMemory(o, 10).options, "--chains / --tune / --draws");
  // The defaults on the largest problem we solve (95-D) need well under 1 GiB.
  EXPECT_LT(EstimateSolveMemory(SolverOptions{}, 95).bytes, 1 << 30);
  ASSERT_TRUE(AvailableMemoryBytes().has_value());
  EXPECT_GT(*AvailableMemoryBytes(), 0.0);
}

TEST(SolveMemory, AHugeRunIsRefusedBeforeAllocatingNamingTheOption) {
  const std::string dir = testing::FreshTestDir("solve_memory");
  ASSERT_EQ(testing::Nsfg("generate range-only --seed 2 --out " + dir + "/ro.fg").status, 0);
  struct Case {
    const char* args;
    const char* option;
  };
  for (const Case& c : {Case{"--nlive 2000000000", "lower --nlive / --max-iterations"},
                        Case{"--solver nuts --chains 1000000 --draws 1000000", "--chains"},
                        Case{"--solver smc --num-particles 2000000000", "--num-particles"}}) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto run =
        testing::Nsfg("solve " + dir + "/ro.fg --quiet --out " + dir + "/out " + c.args);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(run.status, 2) << c.args << ": " << run.out;
    EXPECT_THAT(run.out, ::testing::HasSubstr("needs an estimated")) << c.args;
    EXPECT_THAT(run.out, ::testing::HasSubstr(c.option)) << c.args;
    EXPECT_LT(seconds, 20.0) << c.args << ": refused only after working";
    EXPECT_FALSE(std::filesystem::exists(dir + "/out")) << c.args;
  }
}

}  // namespace
}  // namespace nsfg::cli
