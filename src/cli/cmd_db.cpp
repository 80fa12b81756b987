// `innermouth db check PATH` and `innermouth db pack DIR --out FILE`.
#include <cstdio>
#include <string>

#include "cli/commands.h"
#include "core/error.h"
#include "core/problems.h"
#include "pipeline/databases.h"

namespace im::cli {

namespace {

std::string summary_line(const std::string& path, const DbSummary& s) {
  return path + ": " + db_kind_name(s.kind) + (s.packed ? " (pack)" : "") + ", " + std::to_string(s.images) +
         " images of " + std::to_string(s.width) + "x" + std::to_string(s.height) +
         (s.detail.empty() ? "" : ", " + s.detail);
}

}  // namespace

Runner setup_db(CLI::App& app) {
  auto* db = app.add_subcommand("db", "Check or pack a mouth or tongue database (docs/formats.md)");
  db->require_subcommand(1);

  struct Args {
    std::string check_path, pack_dir, pack_out;
    bool quiet = false;
  };
  auto a = std::make_shared<Args>();
  auto* check = db->add_subcommand(
      "check", "Validate a database directory or pack and report every problem, one per line on stdout "
               "(FILE: FIELD: what was expected). Exit 0 when clean, 1 when any problem was found");
  check->add_option("path", a->check_path, "Database directory (manifest.json) or pack file")->required();
  check->add_flag("-q,--quiet", a->quiet, "Print only the problems");
  auto* pack = db->add_subcommand(
      "pack", "Write a database directory as one versioned, checksummed binary file that loads by mapping");
  pack->add_option("dir", a->pack_dir, "Database directory (manifest.json)")->required();
  pack->add_option("--out", a->pack_out, "Pack file to write (temp, then rename)")->required();
  pack->add_flag("-q,--quiet", a->quiet, "No summary on stderr");

  return [db, check, pack, a]() -> int {
    if (!*db) return -1;
    if (*check) {
      Problems p(Problems::Mode::kCollectAll);
      const DbSummary s = check_db(a->check_path, p);
      for (const auto& l : p.lines()) std::printf("%s\n", l.c_str());
      std::fflush(stdout);
      if (!p.empty()) {
        std::fprintf(stderr, "innermouth: %s: %zu problem%s\n", a->check_path.c_str(), p.size(),
                     p.size() == 1 ? "" : "s");
        return kExitInput;
      }
      if (!a->quiet) std::fprintf(stderr, "innermouth: %s: ok\n", summary_line(a->check_path, s).c_str());
      return kExitOk;
    }
    if (*pack) {
      const DbSummary s = pack_db(a->pack_dir, a->pack_out);
      if (!a->quiet) std::fprintf(stderr, "innermouth: wrote %s\n", summary_line(a->pack_out, s).c_str());
      return kExitOk;
    }
    return -1;
  };
}

}  // namespace im::cli
