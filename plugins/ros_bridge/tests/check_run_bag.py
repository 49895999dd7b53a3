"""Reads the bag of an `amflow run --bag` with Debian's python3-rosbag and
its run.db with sqlite3, both independent of amflow's code, and prints what
test_run_bag.cpp checks as one JSON object:
  topics: {topic: {type, count, first, last}} (header stamps, s)
  clouds: {topic: [points of each message]}
  images: {topic: {width, height, encoding, all_data_ok}}
  tf_children: the child frames on /tf
  tf_static: [{parent, child, translation, rotation (x y z w)}] on /tf_static
  diffs: {name: max |bag - run.db|} for values of one output both recorded
Usage: check_run_bag.py RUN.bag RUN.db"""
import json
import sqlite3
import sys

import rosbag


def main():
    bag_path, db_path = sys.argv[1], sys.argv[2]
    out = {"topics": {}, "clouds": {}, "images": {}, "tf_children": [], "tf_static": [],
           "diffs": {}}
    bag_values = {}  # (topic, field) -> {stamp_ns: value}
    with rosbag.Bag(bag_path) as bag:
        out["compression"] = bag.get_compression_info().compression
        info = bag.get_type_and_topic_info().topics
        for topic, t in info.items():
            out["topics"][topic] = {"type": t.msg_type, "count": t.message_count}
        children = set()
        for topic, msg, _ in bag.read_messages():
            entry = out["topics"][topic]
            if hasattr(msg, "header"):
                s = msg.header.stamp.to_sec()
                entry.setdefault("first", s)
                entry["last"] = s
            kind = entry["type"]
            if kind == "sensor_msgs/PointCloud2":
                out["clouds"].setdefault(topic, []).append(msg.width * msg.height)
            elif kind == "sensor_msgs/Image":
                im = out["images"].setdefault(
                    topic, {"width": msg.width, "height": msg.height,
                            "encoding": msg.encoding, "all_data_ok": True})
                if len(msg.data) != msg.step * msg.height or msg.step < msg.width * 3:
                    im["all_data_ok"] = False
            elif kind == "tf2_msgs/TFMessage" and topic == "/tf_static":
                for x in msg.transforms:
                    t, q = x.transform.translation, x.transform.rotation
                    out["tf_static"].append({"parent": x.header.frame_id,
                                             "child": x.child_frame_id,
                                             "translation": [t.x, t.y, t.z],
                                             "rotation": [q.x, q.y, q.z, q.w]})
            elif kind == "tf2_msgs/TFMessage":
                for x in msg.transforms:
                    children.add(x.child_frame_id)
            elif kind == "nav_msgs/Odometry":
                ns = msg.header.stamp.to_nsec()
                bag_values.setdefault((topic, "p.x"), {})[ns] = msg.pose.pose.position.x
                bag_values.setdefault((topic, "p.z"), {})[ns] = msg.pose.pose.position.z
            elif kind == "geometry_msgs/WrenchStamped":
                ns = msg.header.stamp.to_nsec()
                bag_values.setdefault((topic, "f.z"), {})[ns] = msg.wrench.force.z
            elif kind == "geometry_msgs/PoseStamped":
                ns = msg.header.stamp.to_nsec()
                bag_values.setdefault((topic, "position.y"), {})[ns] = msg.pose.position.y
        out["tf_children"] = sorted(children)
    db = sqlite3.connect(db_path)
    for (topic, field), values in sorted(bag_values.items()):
        table = "ts:" + topic.strip("/").replace("/", ".", 1)
        try:
            rows = db.execute('SELECT t, "%s" FROM "%s"' % (field, table)).fetchall()
        except sqlite3.Error:
            continue  # not recorded in run.db
        worst, matched = 0.0, 0
        for t, v in rows:
            ns = int(round(t * 1e9))
            b = values.get(ns)
            if b is None or v is None:
                continue
            matched += 1
            worst = max(worst, abs(b - v))
        out["diffs"][topic + " " + field] = {"matched": matched, "rows": len(rows),
                                             "max_abs": worst}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
