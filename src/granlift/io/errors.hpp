#pragma once
// The two kinds of error the CLI tells apart from a failure of the program (exit status 2 for
// bad input, 4 for an output that could not be written; README).
#include <stdexcept>

namespace granlift {

// Bad user input (config, override, CSV). The message names the key, value or file:line.
// The CLI prints it on one line and exits with status 2.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// An output file could not be written although its folder was usable: the disk or quota is
// full, or the device failed (ENOSPC, EDQUOT, EIO, ...). The message names the file and the
// system's reason. Distinct from InputError: the input was fine, the run may be repeated once
// there is room. The previous version of the file, if any, is left in place.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

} // namespace granlift
