"""QoS profiles of the topic contract (docs/architecture.md, "QoS")."""

from rclpy.qos import (
    DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

# High-rate streams (1 kHz joint states, sensor data): reliable with a deep queue, so that a
# recorder or a reliable subscriber loses nothing at the VM's stalls; best-effort subscribers
# still match a reliable publisher.
STREAM = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                    reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
# Commands: reliable, a short queue (a late command is worth less than the next one).
COMMAND = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                     reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
# Latched state (protective stop): the last value reaches late joiners.
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
