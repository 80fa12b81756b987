// Subcommands that live outside main.cpp. Each setup function adds its
// subcommand(s) to the app and returns a runner; main() calls the runner of
// the subcommand that was given (runner returns an exit code, or -1 when its
// subcommand was not the one parsed). Runners throw InputError / UsageError /
// vk::VulkanError like the rest of the CLI; main() maps them to exit codes.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace im::cli {

using Runner = std::function<int()>;

Runner setup_db(CLI::App& app);       // db check, db pack
Runner setup_dataset(CLI::App& app);  // make-dataset
Runner setup_plan(CLI::App& app);     // plan
Runner setup_teeth(CLI::App& app);    // teeth
Runner setup_preview(CLI::App& app);  // preview

// The preview command's arguments and body (the demo calls it too).
struct PreviewArgs {
  std::string dataset, animation, landmarks, teeth, teeth_landmarks, syllables, tongue_db, wall, out, frames, view,
      size = "1280x720", device;
  bool force = false, quiet = false;
};
int run_preview(const PreviewArgs& a);

}  // namespace im::cli

namespace im::teeth {
struct TeethExtraction;
}
namespace im::model {
struct TeethModel;
}

namespace im::cli {

// teeth.json (docs/formats.md): the extraction and the model's numbers; by
// `teeth` and in `preview`'s teeth/.
std::string teeth_summary_json(const teeth::TeethExtraction& ex, const model::TeethModel& m, const std::string& image);

}  // namespace im::cli
