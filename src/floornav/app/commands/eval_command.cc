// floornav eval [--split tune|validation|both] [--suite quick|full] [--study NAME]...
//               [--merge [--from RESULTS.json]] [--out DIR] [--splits FILE] [--data DIR]
//               [--commit HASH]
// Runs the accuracy studies (eval/studies) on the fixed splits and writes DIR/results.json and
// DIR/results.md (the tune/validation table); with --merge the other studies of the
// DIR/results.json already there are kept (and --from takes the fresh studies from another
// run's results.json instead of running them). Progress goes to stderr.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "floornav/app/command.h"
#include "floornav/app/config.h"
#include "floornav/core/file_util.h"
#include "floornav/eval/splits.h"
#include "floornav/eval/studies/suite.h"

namespace floornav::app {
namespace {

struct EvalArgs {
  std::string split = "both";
  std::string suite = "full";
  std::vector<std::string> studies;  // empty: every study
  std::string out_dir = "out/eval";
  std::string splits_file = eval::DefaultSplitsPath();
  std::string data_dir;
  std::string commit;
  bool merge = false;  // keep the studies of OUT/results.json that are not run now
  std::string from;    // with merge: take the fresh studies from this results.json, not a run
};

// The results already in `path`, to merge the fresh studies into.
Expected<eval::studies::StoredResults> ReadEarlierResults(const std::string& path) {
  auto text = ReadFile(path);
  if (!text) return tl::unexpected(Annotate(text.error(), "--merge"));
  const nlohmann::json j = nlohmann::json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return MakeError(ErrorCode::kParse, "--merge {}: not JSON", path);
  auto stored = eval::studies::FromJson(j);
  if (!stored) return tl::unexpected(Annotate(stored.error(), "--merge " + path));
  return stored;
}

std::string DataDir(const std::string& flag) {
  if (!flag.empty()) return flag;
  const char* env = std::getenv("FLOORNAV_SHARED_DATA");
  return env ? env : "../shared/data";
}

Expected<void> Run(const EvalArgs& args, const GlobalOptions& globals) {
  auto config = LoadFloornavConfig(globals);
  if (!config) return tl::unexpected(config.error());
  auto splits = eval::LoadSplits(args.splits_file);
  if (!splits) return tl::unexpected(splits.error());
  eval::studies::SuiteOptions options;
  options.data_dir = DataDir(args.data_dir);
  if (args.split == "both") {
    options.splits = {"tune", "validation"};
  } else {
    options.splits = {args.split};
  }
  options.quick = args.suite == "quick";
  options.studies = args.studies;
  options.vision = config->vision;
  options.run = MakeRunConfig(*config);
  const std::filesystem::path out(args.out_dir);
  std::optional<eval::studies::StoredResults> earlier;
  if (!args.from.empty() && !args.merge)
    return MakeError(ErrorCode::kUsage, "--from needs --merge (it names the studies to merge in)");
  if (args.merge) {  // checked before the long run, so that a bad table fails at once
    auto read = ReadEarlierResults((out / "results.json").string());
    if (!read) return tl::unexpected(read.error());
    if (auto ok = eval::studies::CheckMergeable(read->results, args.suite, options.splits); !ok)
      return tl::unexpected(Annotate(ok.error(), "--merge"));
    earlier = std::move(*read);
  }
  if (auto ok = EnsureDirectory(args.out_dir); !ok) return ok;

  const eval::studies::Provenance here{args.commit, args.splits_file, options.data_dir};
  eval::studies::StoredResults stored;
  if (!args.from.empty()) {
    auto read = ReadEarlierResults(args.from);
    if (!read) return tl::unexpected(Annotate(read.error(), "--from"));
    stored = std::move(*read);
  } else {
    auto fresh = eval::studies::RunSuite(options, *splits, [](const std::string& line) {
      std::fprintf(stderr, "eval: %s\n", line.c_str());
    });
    if (!fresh) return tl::unexpected(fresh.error());
    stored = {std::move(*fresh), here};
  }
  if (earlier) {
    auto merged = eval::studies::MergeResults(*earlier, stored.results, stored.provenance.commit);
    if (!merged) return tl::unexpected(Annotate(merged.error(), "--merge"));
    stored = std::move(*merged);
    // The table names the splits file and data this command was given.
    stored.provenance.splits_file = here.splits_file;
    stored.provenance.data_dir = here.data_dir;
  }
  const eval::studies::SuiteResults* results = &stored.results;
  const eval::studies::Provenance& provenance = stored.provenance;
  if (auto ok = WriteFileAtomic((out / "results.json").string(),
                                eval::studies::ToJson(*results, provenance).dump(2) + "\n");
      !ok) {
    return ok;
  }
  const std::string markdown = eval::studies::ToMarkdown(*results, provenance);
  if (auto ok = WriteFileAtomic((out / "results.md").string(), markdown); !ok) return ok;
  if (!globals.json) std::printf("%s", markdown.c_str());
  return {};
}

FLOORNAV_COMMAND(eval, "eval",
                 "Accuracy studies on the fixed tune/validation splits: results.json, results.md") {
  auto args = std::make_shared<EvalArgs>();
  cmd.add_option("--split", args->split, "tune, validation or both")
      ->check(CLI::IsMember({"tune", "validation", "both"}));
  cmd.add_option("--suite", args->suite, "quick (the tests' subset) or full")
      ->check(CLI::IsMember({"quick", "full"}));
  cmd.add_option("--study", args->studies,
                 "run only this study (repeatable): vision, planning, calibration, acceptance "
                 "(with the full suite's continuous runs), localization (map windows and the real "
                 "laser logs), mission or exploration")
      ->check(CLI::IsMember(std::vector<std::string>(std::begin(eval::studies::kStudyNames),
                                                     std::end(eval::studies::kStudyNames))));
  cmd.add_flag("--merge", args->merge,
               "keep the studies of OUT/results.json that are not run now (each row's commit is "
               "recorded); the suite and splits must match");
  cmd.add_option("--from", args->from,
                 "with --merge: merge the studies of this results.json (another run's) instead "
                 "of running them")
      ->check(CLI::ExistingFile);
  cmd.add_option("--out", args->out_dir, "write DIR/results.json and DIR/results.md");
  cmd.add_option("--splits", args->splits_file, "the splits file (default: the repository's)")
      ->check(CLI::ExistingFile);
  cmd.add_option("--data", args->data_dir,
                 "shared data folder (default: $FLOORNAV_SHARED_DATA or ../shared/data)");
  cmd.add_option("--commit", args->commit, "the commit the build came from (for the report)");
  return [args](const GlobalOptions& globals) { return Run(*args, globals); };
}

}  // namespace
}  // namespace floornav::app
