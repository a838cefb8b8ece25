"""The live pose service over ZeroMQ: `protocol` (messages), `frames` (wire <-> the tracker's types),
`server` (`maris serve`), `client`, `sources` (replay, sim), `recorder` (MCAP, Foxglove), `security`
(CurveZMQ), `process` (a `maris serve` child process, for the closed loop and the bench), `config`,
`mailbox`, `listen`. docs/protocol.md describes the sockets and messages for clients in any language."""
