// Bench records (results/table.h ReadBenchRecords -> Summarize -> the three
// table formats, as `nsfg table` runs them). Input: up to three record
// files separated by NUL bytes, as DIR/records/r<i>.json. InputError naming
// the folder or a record, or tables without a NaN or inf in them.
#include <fstream>

#include "results/table.h"
#include "tests/fuzz/estimate_checks.h"

NSFG_FUZZ_TARGET(bench_records) {
  using namespace nsfg;
  const std::string dir = fuzz::FreshScratchDir("suite");
  const std::string records = fuzz::FreshScratchDir("suite/records");
  const auto parts = fuzz::SplitInput(data, size, 3);
  for (std::size_t i = 0; i < parts.size(); ++i)
    fuzz::WriteScratch("suite/records/r" + std::to_string(i) + ".json", parts[i]);
  std::vector<BenchRecord> read;
  if (!fuzz::ParseOrInputError(dir, [&] { read = ReadBenchRecords({dir}); })) return;
  SummaryTable table;
  std::string md, csv, tex;
  // Summarising records that read is not input validation any more: any
  // exception here is a finding.
  try {
    table = Summarize(read);
    md = FormatMarkdown(table);
    csv = FormatCsv(table);
    tex = FormatLatex(table);
  } catch (const std::exception& e) {
    fuzz::Fail("tables of records that read threw", e.what());
  }
  for (const TableRow& row : table.rows)
    for (const auto& [key, m] : row.metrics)
      if (!std::isfinite(m.mean) || (m.ci95 && !std::isfinite(*m.ci95)))
        fuzz::Fail("non-finite summary of " + key);
  fuzz::ExpectNoNonFiniteText("the CSV table", csv);
}
