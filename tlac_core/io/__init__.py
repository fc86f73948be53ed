"""Other tools' result files in and out: OpenFAST .outb/.out, HAWC2 .sel/.dat, gtsdf .hdf5.

``read_result(path, fmt="auto")`` returns a :class:`TimeSeries` (channels under the file's own
names and units) and the file's bytes' sha256; ``channel_map`` turns those channels into tlac's
(SI units, tlac signs). Writers: ``write_outb`` and ``write_gtsdf``. Pure file formats: no store,
no turbine model (the import into the store is tlac_core.workflow.imports).
"""

from .channel_map import ChannelMap, MapEntry, apply_map, load_channel_map, preset_for
from .gtsdf import read_gtsdf, write_gtsdf
from .hawc2 import parse_sel, read_hawc2
from .openfast import read_out, read_outb, write_outb
from .readers import FORMATS, SourceFile, read_result
from .timeseries import ReadError, TimeSeries

__all__ = ["FORMATS", "ChannelMap", "MapEntry", "ReadError", "SourceFile", "TimeSeries", "apply_map",
           "load_channel_map", "parse_sel", "preset_for", "read_gtsdf", "read_hawc2", "read_out", "read_outb",
           "read_result", "write_gtsdf", "write_outb"]
