# CAN transport (SocketCAN, userspace shared-memory bus), candump logs, JR3 and CiA 402 drivers.
teleassist_module(drivers DEPS teleassist::config teleassist::ipc Threads::Threads PRIVATE_DEPS fmt::fmt)
