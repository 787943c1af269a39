"""Reads a bag of `vilc bag export` with Debian's Python rosbag (python3-rosbag)
for the bag tests (ros_bag_test.cc): an implementation of the bag format that
shares no code with the C++ rosbag_storage that wrote it.

Usage: /usr/bin/python3 ros_bag_check.py BAG OUT_DIR IMAGE_INDEX

Writes OUT_DIR/dump.json (the topics with their types and counts, the stamps
of images, joint states and commanded trajectories in ns, image message
IMAGE_INDEX's size and encoding, the first camera_info, joint_states message
IMAGE_INDEX, the first run ATE, the exit code of `rosbag info`) and
OUT_DIR/image.raw (the pixels of image IMAGE_INDEX).
"""

import json
import os
import subprocess
import sys

import rosbag


def main():
    bag_path, out_dir, image_index = sys.argv[1], sys.argv[2], int(sys.argv[3])
    dump = {"topics": {}, "image_stamps": [], "joint_stamps": [], "trajectory_stamps": []}
    with rosbag.Bag(bag_path) as bag:
        info = bag.get_type_and_topic_info()
        for topic, t in info.topics.items():
            dump["topics"][topic] = {"type": t.msg_type, "count": t.message_count}
        for topic, msg, _ in bag.read_messages():
            if topic == "/vilc/camera/image_raw":
                if len(dump["image_stamps"]) == image_index:
                    dump["image"] = {"width": msg.width, "height": msg.height,
                                     "encoding": msg.encoding, "step": msg.step}
                    with open(os.path.join(out_dir, "image.raw"), "wb") as f:
                        f.write(bytes(msg.data))
                dump["image_stamps"].append(msg.header.stamp.to_nsec())
            elif topic == "/joint_states":
                if len(dump["joint_stamps"]) == image_index:
                    dump["joint_names"] = list(msg.name)
                    dump["joint_positions"] = list(msg.position)
                dump["joint_stamps"].append(msg.header.stamp.to_nsec())
            elif topic == "/vilc/commanded_trajectory":
                dump["trajectory_stamps"].append(msg.header.stamp.to_nsec())
            elif topic == "/vilc/camera/camera_info" and "camera_info" not in dump:
                dump["camera_info"] = {"width": msg.width, "height": msg.height,
                                       "distortion_model": msg.distortion_model,
                                       "K": list(msg.K), "D": list(msg.D), "P": list(msg.P)}
            elif topic == "/vilc/run_ate" and "run_ate" not in dump:
                dump["run_ate"] = msg.data
    info = subprocess.run(["/usr/bin/python3", "/usr/bin/rosbag", "info", bag_path],
                          capture_output=True, check=False)
    dump["rosbag_info_rc"] = info.returncode
    with open(os.path.join(out_dir, "dump.json"), "w", encoding="utf-8") as f:
        json.dump(dump, f)


if __name__ == "__main__":
    main()
