# Golden: the metadata.yaml rosbag2 Jazzy (0.26.x, mcap storage) writes for a small bag, written by hand
# from rosbag2's format (rosbag2_storage/include/rosbag2_storage/yaml.hpp and src/rosbag2_storage/qos.cpp,
# tag 0.26.5: the keys in this order; QoS version 9, policies by name; rmw's RMW_DURATION_INFINITE
# = INT64_MAX ns = 9223372036 s + 854775807 ns; an empty string as "", an empty custom_data as ~).
# The bag: directory rosbag2_jazzy, two topics, fixed record times (ns since the epoch):
#   /chatter    std_msgs/msg/String     keep_last 10, reliable, volatile   3 messages at t0, t0+100 ms, t0+200 ms
#   /tf_static  tf2_msgs/msg/TFMessage  keep_last 1, reliable, transient_local   1 message at t0+50 ms
# with t0 = 1700000000000000000 and custom_data {recorder: "spacecraft_gnc test"}.
# type_description_hash: rosidl's, from .venv/share/<pkg>/msg/<Type>.json ("type_hashes").
# Used by test/unit/spacecraft_gnc/test_bag_jazzy_format.py.
rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 200000000
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  message_count: 4
  topics_with_message_count:
    - topic_metadata:
        name: /chatter
        type: std_msgs/msg/String
        serialization_format: cdr
        offered_qos_profiles:
          - history: keep_last
            depth: 10
            reliability: reliable
            durability: volatile
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
      message_count: 3
    - topic_metadata:
        name: /tf_static
        type: tf2_msgs/msg/TFMessage
        serialization_format: cdr
        offered_qos_profiles:
          - history: keep_last
            depth: 1
            reliability: reliable
            durability: transient_local
            deadline:
              sec: 9223372036
              nsec: 854775807
            lifespan:
              sec: 9223372036
              nsec: 854775807
            liveliness: automatic
            liveliness_lease_duration:
              sec: 9223372036
              nsec: 854775807
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087
      message_count: 1
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - rosbag2_jazzy.mcap
  files:
    - path: rosbag2_jazzy.mcap
      starting_time:
        nanoseconds_since_epoch: 1700000000000000000
      duration:
        nanoseconds: 200000000
      message_count: 4
  custom_data:
    recorder: spacecraft_gnc test
  ros_distro: jazzy
