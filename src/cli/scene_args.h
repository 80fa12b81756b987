// The inputs and view options that `preview` and `render` share: --dataset
// or the inputs one by one, --view and --size, parsed the same way.
#pragma once
#include <CLI/CLI.hpp>
#include <string>

#include "detail/detail.h"
#include "detail/search_policy.h"
#include "pipeline/inputs.h"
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
// Detailization's options, as every command that runs it takes them:
// --detail-colour keep|paper (the preset: detail/detail.h keep_teeth_options
// or paper_detail_options; each command's default is given at add_to), then
// --no-seamless, --poisson-colour rgb|luma, --patch-colour database|shifted,
// --poisson-band K, --poisson-agree T and --patch-distance ssd|mean-removed,
// each overriding the preset when
// given.
struct DetailChoice {
  std::string preset = "keep";
  bool no_seamless = false;
  std::string poisson_colour, patch_colour, patch_distance;  // empty: the preset's
  int poisson_band = 0, poisson_agree = -1;
  CLI::Option *band_opt = nullptr, *agree_opt = nullptr;
  // `seamless_help`: the --no-seamless line (eval's differs); `preset`: the
  // command's default behaviour ("keep" or "paper").
  void add_to(CLI::App* c, const std::string& seamless_help = "Skip the Poisson seamless transition",
              const std::string& preset = "keep");
  DetailOptions options() const;
};
// The mode they give (--exhaustive wins; UsageError for both with another mode).
SearchMode search_mode(const std::string& search, bool exhaustive);
// UsageError for --search pruned with --patch-distance mean-removed (the
// bounds bound the plain SSD: that search is brute force only).
void check_detail_search(const DetailOptions& o, SearchMode m);

}  // namespace im::cli
