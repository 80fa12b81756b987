// `innermouth plan`: timed syllables (a syllable file, a TextGrid, or plain
// text through flite) -> the tongue schedule (src/phonetics/planner.h).
#include <cmath>
#include <cstdio>
#include <string>

#include "cli/commands.h"
#include "core/error.h"
#include "core/image.h"
#include "phonetics/syllables.h"
#include "pipeline/databases.h"
#include "tonguedb/schedule.h"
#include "phonetics/align.h"
#include "phonetics/combinations.h"
#include "phonetics/flite_timing.h"
#include "phonetics/planner.h"
#include "phonetics/textgrid.h"

namespace im::cli {

Runner setup_plan(CLI::App& app) {
  struct Args {
    std::string syllables, textgrid, text, audio, tier, tongue_db, out, write_syllables;
    double fps = 30.0;
    int frames = 0;
    bool json = false, list = false;
  };
  auto a = std::make_shared<Args>();
  auto* c = app.add_subcommand(
      "plan", "Plan the tongue (paper 5.2): timed syllables -> units -> the 149 phoneme combinations of Table 4 -> "
              "for every animation frame the tongue image to show (combination, image, part)");
  auto* src = c->add_option_group("timings", "Where the syllable timings come from (one of)");
  src->add_option("--syllables", a->syllables, "Syllable file, one \"te: 79\" per line (docs/formats.md)");
  src->add_option("--textgrid", a->textgrid, "Praat TextGrid with a phone tier (Montreal Forced Aligner output; "
                                             "ARPAbet or IPA)");
  src->add_option("--text", a->text, "Plain text, timed by flite's synthetic voice (cmu_us_kal), or with --audio the "
                                     "words said in the recording");
  src->add_flag("--list-combinations", a->list, "Print the 149 combination names, one per line, and exit");
  src->require_option(1);
  c->add_option("--audio", a->audio, "A recording (WAV, 16-bit PCM) of --text: pocketsphinx aligns its words, "
                                     "flite splits them into syllables")
      ->needs(c->get_option_group("timings")->get_option("--text"));
  c->add_option("--tier", a->tier, "TextGrid phone tier name (default: \"phones\", else the only interval tier)");
  c->add_option("--fps", a->fps, "Animation frame rate, for --textgrid and --text (seconds -> frames)")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1000.0));
  c->add_option("--frames", a->frames,
                "Animation length in frames (default: the last syllable's frame + 1 s of frames)")
      ->check(CLI::Range(1, kMaxFrame + 1));
  c->add_option("--tongue-db", a->tongue_db,
                "Tongue database (directory or pack) whose set sizes the schedule uses (default: 4 in, 3 peak, "
                "4 out images per set)");
  c->add_flag("--json", a->json, "Print JSON {syllables, combinations, frames} instead of a table");
  c->add_option("--out", a->out, "Write the output to FILE (temp, then rename) instead of stdout");
  c->add_option("--write-syllables", a->write_syllables,
                "Also write the timings as a syllable file (from --textgrid or --text)");

  return [c, a]() -> int {
    if (!*c) return -1;
    if (a->list) {
      std::string s;
      for (const auto& comb : phon::all_combinations()) s += comb.name + "\n";
      if (a->out.empty()) std::fputs(s.c_str(), stdout);
      else write_text_atomic(a->out, s);
      return kExitOk;
    }
    std::vector<phon::ParsedSyllable> syl;
    std::string name;
    int frames = a->frames;
    auto default_frames = [&](int last) {
      return frames > 0 ? frames : int(std::min<long long>(kMaxFrame + 1LL, last + std::llround(a->fps) + 1LL));
    };
    if (!a->syllables.empty()) {
      name = a->syllables;
      syl = load_syllable_file(a->syllables, frames);  // FILE:LINE:COL errors
      if (syl.empty()) throw InputError(where(name, "", "no syllables (expected at least one \"te: 79\" line)"));
      frames = default_frames(syl.back().frame);
    } else {
      std::vector<SyllableLine> lines;
      if (!a->textgrid.empty()) {
        name = a->textgrid;
        lines = phon::syllables_from_textgrid(a->textgrid, a->fps, nullptr, a->tier);
      } else if (!a->audio.empty()) {
        name = a->audio;
        lines = phon::syllables_from_audio(a->audio, a->text, a->fps);
      } else {
        name = "--text";
        lines = phon::syllables_from_text(a->text, a->fps);
      }
      if (lines.empty()) throw InputError(where(name, "", "no syllables (expected at least one)"));
      frames = default_frames(lines.back().frame);
      if (!a->write_syllables.empty())
        write_syllables(a->write_syllables, lines,
                        "timings from " + name + " at " + std::to_string(a->fps) + " fps");
      syl = parse_syllable_lines(lines, name, frames);
    }
    const phon::SetShapes shapes =
        a->tongue_db.empty() ? phon::uniform_shapes(4, 3, 4) : im::shapes_from_db(load_tongue_db_any(a->tongue_db));
    const phon::Plan plan = phon::plan_tongue(syl, frames, shapes);
    const std::string s = a->json ? phon::plan_to_json(plan) : phon::plan_to_table(plan);
    if (a->out.empty()) std::fputs(s.c_str(), stdout);
    else write_text_atomic(a->out, s);
    return kExitOk;
  };
}

}  // namespace im::cli
