# The pose service's default configuration (`maris serve`). Every key is optional; docs/protocol.md
# describes the sockets. Paths are relative to this file.
schema: 1
bind: 127.0.0.1            # any other address requires `keys` (CurveZMQ)
ports:
  frames: 5560             # PULL: clients PUSH Frame messages here
  poses: 5561              # PUB: pose, rejected and heartbeat messages
  control: 5562            # REP: status, select_target, reset, shutdown
object: pipe_orange        # the target: a bundled object's name or a mesh path
rig: ../calib/maris_stereo.yaml
tracker:                   # TrackerConfig switches
  arm_mask: true
  segnet: true
  depth: true
heartbeat_s: 1.0
pose_queue_per_subscriber: 100   # PUB high-water mark: a slow subscriber loses messages beyond this, nobody waits
keys: null                 # directory from `maris keys generate` (server.key_secret); required off loopback
authorized_clients: null   # directory of client public keys; null: any client that knows the server key
