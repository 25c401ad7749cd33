scanpaint_add_library(tracking
  SOURCES
    fastrak_protocol.cpp
    fastrak_source.cpp
    object_reference.cpp
    one_euro_filter.cpp
    opentrack_source.cpp
    pivot_calibration.cpp
    pose_log.cpp
    pose_queue.cpp
    pose_source.cpp
    replay_source.cpp
    sample_age.cpp
    serial_port.cpp
    virtual_fastrak.cpp
    virtual_world.cpp
  DEPS scanpaint::core scanpaint::io Threads::Threads)
