#pragma once
// Every exit code of the gdsweep command line, in one place (README "Exit codes"). The engine
// reports what went wrong as a status or an exception; sweeps/cli maps them onto these.
namespace gds {

inline constexpr int kExitOk = 0;           // done (a sweep with failed runs included: see `gdsweep status`)
inline constexpr int kExitFailure = 1;      // an unexpected error (a bug, or a plot script that failed)
inline constexpr int kExitBadInput = 2;     // bad input: the key, the value and the rule are named; nothing written
inline constexpr int kExitRunFailed = 3;    // the run went numerically unstable (stored with the reason)
inline constexpr int kExitIoError = 4;      // output could not be written (disk full: the last good state is kept)
inline constexpr int kExitInterrupted = 5;  // stopped before the end (signal, --max-walltime): rerun to resume
inline constexpr int kExitBusy = 6;         // the sweep folder is in use by another process

}  // namespace gds
