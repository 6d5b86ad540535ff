"""Opening the HDF5 files of a sweep folder, with a message that says what to do when one is damaged."""
import h5py


class DamagedFileError(OSError):
    """A store or run file that exists but cannot be read as HDF5 (truncated, overwritten, not HDF5).

    An OSError, as h5py's own error was; `path` is the file, and the message says how to repair it.
    """

    def __init__(self, path, message):
        super().__init__(message)
        self.path = path


def h5_reason(e):
    """h5py's explanation without its 'Unable to open file' preamble: 'truncated file: eof = ...'."""
    text = str(e)
    if text.startswith("Unable to open file (") and text.endswith(")"):
        text = text[len("Unable to open file ("):-1]
    if "signature not found" in text:
        text = "not an HDF5 file: " + text
    return text


def open_h5(path, what, advice):
    """h5py.File(path, 'r'); a file that is there but not readable HDF5 raises DamagedFileError.

    `what` names the file's role ("the sweep store"), `advice` the repair ("run `gdsweep maps DIR`
    to rebuild it"). Errors of the file system itself (missing file, no permission: h5py sets
    errno for them) are raised as h5py raises them.
    """
    try:
        return h5py.File(path, "r")
    except OSError as e:
        if e.errno is not None:
            raise
        raise DamagedFileError(path, f"{path}: {what} is damaged ({h5_reason(e)}); {advice}") from e
