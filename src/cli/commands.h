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
Runner setup_encode(CLI::App& app);   // encode
Runner setup_render(CLI::App& app);   // render
Runner setup_restore(CLI::App& app);  // restore
Runner setup_eval(CLI::App& app);     // eval

// Progress lines on stderr, or none when `quiet`.
std::function<void(const std::string&)> say_unless(bool quiet);

}  // namespace im::cli
