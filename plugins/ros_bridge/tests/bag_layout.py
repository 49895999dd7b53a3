#!/usr/bin/python3
"""Independent reader for the tests of bags cut off mid-recording
(test_bag_truncated.cpp, test_bag_player.cpp): with Debian's python3-rosbag,
what a copy of the first CUT bytes of the whole bag BAG keeps, from rosbag's
own index of BAG and from `rosbag reindex` of such a copy.
Usage: bag_layout.py BAG CUT. Prints JSON (only the last two for a BAG
without an index):
  file_size, index_pos, header_end (the first chunk's position);
  chunks: per chunk of BAG, its position, data position and size, compression,
    end (of its data), messages per topic, and `whole_before_cut`: how many of
    its message records end at or before CUT (uncompressed chunks only);
  cut_chunk: the index in chunks of the chunk whose data CUT falls in (null:
    none);
  reindexed: messages per topic of a copy of the first CUT bytes after
    `rosbag reindex` (which keeps the whole chunks), and its stamps of /imu
    header (s.ns strings), if it has that topic."""
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile

import rosbag


def layout(path, cut):
    """BAG's chunks from rosbag's index of it, and where CUT falls."""
    bag = rosbag.Bag(path)
    entries = []  # (index entry, topic)
    for cid, index in bag._connection_indexes.items():
        topic = bag._connections[cid].topic
        entries += [(e, topic) for e in index]
    chunks = []
    cut_chunk = None
    with open(path, "rb") as f:
        for pos, h in sorted(bag._chunk_headers.items()):
            mine = [(e, t) for e, t in entries if e.chunk_pos == pos]
            counts = {}
            for _, t in mine:
                counts[t] = counts.get(t, 0) + 1
            whole = 0
            if h.compression == "none":
                for e, _ in mine:  # a record: u32 header length, header, u32 data length, data
                    f.seek(h.data_pos + e.offset)
                    header_len = struct.unpack("<I", f.read(4))[0]
                    f.seek(header_len, os.SEEK_CUR)
                    data_len = struct.unpack("<I", f.read(4))[0]
                    whole += h.data_pos + e.offset + 8 + header_len + data_len <= cut
            end = h.data_pos + h.compressed_size
            if h.data_pos < cut < end:
                cut_chunk = len(chunks)
            chunks.append({"pos": pos, "data_pos": h.data_pos, "data_size": h.compressed_size,
                           "size": h.uncompressed_size, "compression": h.compression, "end": end,
                           "counts": counts, "whole_before_cut": whole})
    return {"file_size": bag.size, "index_pos": bag._index_data_pos,
            "header_end": chunks[0]["pos"], "chunks": chunks, "cut_chunk": cut_chunk}


def reindexed(path, cut):
    """Messages per topic, and the /imu stamps, of BAG's first CUT bytes
    after `rosbag reindex`."""
    work = tempfile.mkdtemp()
    try:
        copy = os.path.join(work, "cut.bag")
        with open(path, "rb") as src, open(copy, "wb") as dst:
            dst.write(src.read(cut))
        subprocess.run(["rosbag", "reindex", "-q", copy], check=True, capture_output=True)
        with rosbag.Bag(copy) as b:
            info = b.get_type_and_topic_info().topics
            imu = ["%d.%09d" % (m.header.stamp.secs, m.header.stamp.nsecs)
                   for _, m, _ in b.read_messages(topics=["/imu"])]
            return {"reindexed": {t: i.message_count for t, i in info.items()},
                    "reindexed_imu_stamps": imu}
    finally:
        shutil.rmtree(work)


path, cut = sys.argv[1], int(sys.argv[2])
try:
    out = layout(path, cut)
except rosbag.ROSBagUnindexedException:
    out = {}  # a bag never closed: only what reindex keeps
out.update(reindexed(path, cut))
print(json.dumps(out))
