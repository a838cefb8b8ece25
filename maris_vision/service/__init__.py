"""The live pose service over ZeroMQ: `protocol` (messages), `server` (`maris serve`), `client`,
`sources` (replay, sim), `recorder` (MCAP, Foxglove), `security` (CurveZMQ), `load` (benchmark driver).
docs/protocol.md describes the sockets and messages for clients in any language."""
