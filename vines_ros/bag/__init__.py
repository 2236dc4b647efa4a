"""Bags: rosbag2 directories with MCAP storage, written, checked and read (docs/recording.md).

One module per part: :mod:`~vines_ros.bag.errors`; :mod:`~vines_ros.bag.writer`
(:class:`BagWriter`); the MCAP records (:mod:`~vines_ros.bag.mcap_records`), checked one by
one by :func:`scan_mcap` (:mod:`~vines_ros.bag.scan`, its results in
:mod:`~vines_ros.bag.reports`); a bag's files (:mod:`~vines_ros.bag.files`, names in
:mod:`~vines_ros.bag.layout`) and its metadata.yaml (:mod:`~vines_ros.bag.metadata`);
reading a verified bag (:mod:`~vines_ros.bag.reading`); the analysed messages decoded from
their CDR bytes (:mod:`~vines_ros.bag.cdr_views`) into a run (:mod:`~vines_ros.bag.run`).
Names are imported on first use: importing this package imports no rclpy, rosbags or mcap.
"""

from vines_msgs_py.lazy import lazy_exports

_EXPORTS = {
    "BagError": "vines_ros.bag.errors",
    "BrokenBagError": "vines_ros.bag.errors",
    "NotAVinesRunError": "vines_ros.bag.errors",
    "BagTopic": "vines_ros.bag.writer",
    "BagWriter": "vines_ros.bag.writer",
    "DEFAULT_CHUNK_BYTES": "vines_ros.bag.writer",
    "LOG_TIME_CLOCK_KEY": "vines_ros.bag.layout",
    "jazzy_typestore": "vines_ros.bag.layout",
    "McapChannel": "vines_ros.bag.mcap_records",
    "ChunkReport": "vines_ros.bag.reports",
    "McapScan": "vines_ros.bag.reports",
    "scan_mcap": "vines_ros.bag.scan",
    "BagFiles": "vines_ros.bag.files",
    "bag_files": "vines_ros.bag.files",
    "bag_log_time_clock": "vines_ros.bag.metadata",
    "metadata_problems": "vines_ros.bag.metadata",
    "RawMessage": "vines_ros.bag.reading",
    "open_bag": "vines_ros.bag.reading",
    "read_raw_messages": "vines_ros.bag.reading",
    "verify_bag": "vines_ros.bag.reading",
    "CDR_VIEWS": "vines_ros.bag.cdr_views",
    "cdr_decoders": "vines_ros.bag.cdr_views",
    "RunAssembler": "vines_ros.bag.run",
    "read_run": "vines_ros.bag.run",
}
__all__ = sorted(_EXPORTS)
__getattr__ = lazy_exports(_EXPORTS)
