// The inputs and view options that `preview` and `render` share: --dataset
// or the inputs one by one, --view and --size, parsed the same way.
#pragma once
#include <CLI/CLI.hpp>
#include <string>

#include "pipeline/inputs.h"
#include "detail/search_policy.h"
#include "preview/scene.h"

namespace im::cli {

struct SceneArgs {
  std::string dataset, animation, landmarks, teeth, teeth_landmarks, syllables, tongue_db, wall, mouth_db;
  // The timing is required (not in `need_timing`'s group) when false: render
  // also accepts --textgrid / --text instead of --syllables.
  bool syllables_required = true;

  // Adds the options to `c` (--dataset or --animation, one of them required).
  void add_to(CLI::App* c, const std::string& mouth_db_help);
  // The files, checked for completeness (UsageError naming the missing option).
  pipeline::InputFiles files() const;
};

// "yaw,pitch" in degrees (empty: keep `v`); UsageError when malformed.
void parse_view(const std::string& s, preview::View& v);
// "WxH", 16..8192 each; UsageError when malformed.
void parse_size(const std::string& s, int& w, int& h);

// --search auto|pruned|exhaustive and --exhaustive (detail, render).
void add_search_options(CLI::App* c, std::string& search, bool& exhaustive);
// --poisson-colour rgb|luma (DetailOptions::luma_poisson; default rgb, the paper's).
void add_poisson_colour_option(CLI::App* c, std::string& colour);
// --patch-colour database|shifted (DetailOptions::shift_patches; default database, the paper's).
void add_patch_colour_option(CLI::App* c, std::string& colour);
// --poisson-band K (DetailOptions::poisson_band; default 0, the paper's).
void add_poisson_band_option(CLI::App* c, int& band);
// The mode they give (--exhaustive wins; UsageError for both with another mode).
SearchMode search_mode(const std::string& search, bool exhaustive);

}  // namespace im::cli
