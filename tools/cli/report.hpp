// apsolve report SOLUTION MODEL -o FILE.html: the HTML report of a stored solution
// (apsolve/report.hpp; docs/cli.md, "apsolve report").
#pragma once

namespace apsolve::cli {

// argv[0] is "report"; returns the exit status (2: bad input or usage, 3: output failure).
int run_report(int argc, char** argv);

}  // namespace apsolve::cli
