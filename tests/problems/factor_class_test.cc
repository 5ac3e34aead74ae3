// The factor-class table (problems/factors/factor_class.h): every class the
// .fg reader accepts has one entry, every entry has examples, and every
// example is written by its class (Factor::FgFields) so that it reads back
// to the same factor. The gradient of every example is checked in
// gradient_test.cc, its MAP cost in tests/solvers/factor_cost_test.cc.
#include "problems/factors/factor_class.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "problems/factors.h"
#include "problems/fg_io.h"
#include "problems/random.h"

namespace nsfg {
namespace {

Problem ReadExample(const std::string& name, const std::string& fields) {
  std::istringstream in(std::string(kFactorExampleVariables) + "Factor " + name + " " + fields +
                        "\n");
  return ReadFg(in, "example.fg");
}

std::string Written(const Problem& p) {
  std::ostringstream out;
  WriteFg(p, out);
  return out.str();
}

TEST(FactorClassTable, EveryReaderClassHasOneEntry) {
  std::set<std::string> names;
  for (const FactorClass& c : FactorClasses())
    EXPECT_TRUE(names.insert(c.name).second) << c.name << " is listed twice";
  for (const std::string& name : FgFactorClassNames()) {
    const FactorClass* c = FindFactorClass(name);
    ASSERT_NE(c, nullptr) << name;
    EXPECT_EQ(std::string(c->name), name);
  }
  EXPECT_EQ(FindFactorClass("NoSuchFactor"), nullptr);
}

TEST(FactorClassTable, EveryEntryHasAnExampleThatBuildsItsClass) {
  for (const FactorClass& c : FactorClasses()) {
    EXPECT_FALSE(c.examples.empty()) << c.name << " has no example";
    for (const std::string& fields : c.examples) {
      const Problem p = ReadExample(c.name, fields);
      ASSERT_EQ(p.graph.num_factors(), 1) << c.name;
      EXPECT_EQ(std::string(p.graph.factors()[0]->TypeName()), c.name);
    }
  }
}

// Write -> read -> write gives the same text, and the factor read back has
// the same log-likelihood to the bit.
TEST(FactorClassTable, EveryExampleIsWrittenByItsClassAndReadsBack) {
  Rng rng(1234, 5);
  int checked = 0;
  for (const FactorClass& c : FactorClasses())
    for (const std::string& fields : c.examples) {
      const Problem p = ReadExample(c.name, fields);
      const std::string once = Written(p);
      EXPECT_NE(once.find("Factor " + std::string(c.name) + " "), std::string::npos) << once;
      std::istringstream in(once);
      const Problem q = ReadFg(in, "written.fg");
      EXPECT_EQ(Written(q), once) << c.name;
      const Factor& f = *p.graph.factors()[0];
      const Factor& g = *q.graph.factors()[0];
      for (int trial = 0; trial < 10; ++trial) {
        Values x = p.ground_truth;
        for (const Key& k : f.keys()) {
          Eigen::VectorXd v = x.At(k);
          for (int j = 0; j < v.size(); ++j) v[j] += rng.Normal();
          x.Set(k, v);
        }
        EXPECT_EQ(f.LogLikelihood(x), g.LogLikelihood(x)) << c.name;
        ++checked;
      }
    }
  EXPECT_GT(checked, 100);
}

// The mixtures' "Binary" field builds components through the table: exactly
// the classes with a make_component, each of the class it names.
TEST(FactorClassTable, MixtureComponentsComeFromTheTable) {
  int components = 0;
  for (const FactorClass& c : FactorClasses()) {
    if (c.make_component == nullptr) {
      EXPECT_THROW(MakeBinaryFactor(c.name, "X0", "X1", {1.0}, {1.0}), InputError) << c.name;
      continue;
    }
    ++components;
    // The class's own field sizes: a range needs 1 number, a pose 3.
    std::vector<double> z;
    std::unique_ptr<Factor> f;
    for (std::size_t n = 1; n <= 3 && f == nullptr; ++n) {
      z.assign(n, 0.5);
      try {
        f = MakeBinaryFactor(c.name, "A", "B", z, {0.3});
      } catch (const InputError&) {
      }
    }
    ASSERT_NE(f, nullptr) << c.name;
    EXPECT_EQ(std::string(f->TypeName()), c.name);
    EXPECT_EQ(f->keys(), (std::vector<Key>{"A", "B"}));
  }
  EXPECT_EQ(components, 5);  // three ranges, two relative factors
  try {
    MakeBinaryFactor("UnaryR2GaussianPriorFactor", "A", "B", {1.0}, {1.0});
    FAIL() << "a prior is not a component";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "unknown Binary factor class \"UnaryR2GaussianPriorFactor\"");
  }
}

}  // namespace
}  // namespace nsfg
