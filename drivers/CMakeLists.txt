# CAN: bus interface (SocketCAN, in-process virtual bus), DBC codec, candump logs, the rig's
# device codecs. Knows nothing of control laws.
spray_library(spray_drivers DIR ${CMAKE_CURRENT_SOURCE_DIR})
