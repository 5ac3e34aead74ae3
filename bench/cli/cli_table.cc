// `nsfg table`: summary tables of a benchmark suite directory (results/table.h).
#include "bench/cli/cli_table.h"

#include <filesystem>
#include <iostream>
#include <memory>

#include "problems/core.h"
#include "problems/fg_io.h"
#include "results/table.h"

namespace nsfg::cli {
namespace {

struct TableCli {
  std::vector<std::string> dirs;
  std::string format = "md";
  std::string out;
};

int RunTable(const TableCli& cli) {
  if (cli.format != "md" && cli.format != "csv" && cli.format != "latex" && cli.format != "all")
    throw std::invalid_argument("--format: expected md, csv, latex or all, got \"" + cli.format +
                                "\"");
  const std::vector<BenchRecord> records = ReadBenchRecords(cli.dirs);
  const SummaryTable table = Summarize(records);
  struct Output {
    const char* format;
    const char* file;
    std::string text;
  };
  std::vector<Output> outputs;
  if (cli.format == "md" || cli.format == "all")
    outputs.push_back({"md", "summary.md", FormatMarkdown(table)});
  if (cli.format == "csv" || cli.format == "all")
    outputs.push_back({"csv", "summary.csv", FormatCsv(table)});
  if (cli.format == "latex" || cli.format == "all")
    outputs.push_back({"latex", "summary.tex", FormatLatex(table)});

  if (cli.out.empty() && cli.format != "all") {
    std::cout << outputs.front().text;
    return 0;
  }
  // A folder: --format all, an existing folder, or no --out (DIR/tables).
  const std::string folder = cli.out.empty() ? cli.dirs.front() + "/tables"
                             : (cli.format == "all" || std::filesystem::is_directory(cli.out))
                                 ? cli.out
                                 : "";
  if (folder.empty()) {
    WriteFileAtomically(cli.out, outputs.front().text);
    std::cout << "wrote " << cli.out << "\n";
    return 0;
  }
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) throw InputError(folder + ": cannot create the output directory: " + ec.message());
  for (const Output& o : outputs) {
    WriteFileAtomically(folder + "/" + o.file, o.text);
    std::cout << "wrote " << folder << "/" << o.file << "\n";
  }
  return 0;
}

}  // namespace

void AddTableCommand(CLI::App& app) {
  auto cli = std::make_shared<TableCli>();
  CLI::App* table = app.add_subcommand(
      "table",
      "Summarise a benchmark suite directory: per problem class, step and solver the mean and "
      "95 % CI of RMSE, runtime, log Z and the distribution distances (Markdown, CSV, LaTeX)");
  table
      ->add_option("dir", cli->dirs,
                   "Suite directories written by `nsfg bench --out` (several: shards to merge)")
      ->required();
  table->add_option("--format", cli->format,
                    "md (default, to stdout), csv, latex (booktabs) or all (writes "
                    "summary.md/.csv/.tex into --out, default DIR/tables)");
  table->add_option("--out", cli->out,
                    "Write to this file instead of stdout; an existing folder (or any path with "
                    "--format all) gets summary.md/.csv/.tex");
  table->callback([cli]() {
    const int code = RunTable(*cli);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace nsfg::cli
