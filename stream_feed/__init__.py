"""A TCP client of a fixed-size message stream, read by its own thread (the observers' input).

- `stream_feed.feed`: `StreamFeed`, the newest message of a stream (the client's state stream,
  ``c5g-client --state-port``, or the server's packet stream as an ordinary client), decoded by a
  sans-IO reader of `protocol`, reconnected with a backoff when the peer goes away;
- `stream_feed.address`: `parse_address`, a ``HOST:PORT`` flag's peer.

The live view (`teleop-view`) and the bridge (`teleop-bridge`) both read the streams with it. It
imports nothing of the project but `protocol` and `teleop_cli` (the address's grammar, which the
configurations' validators share). Its one error of its own is a ValueError naming the flag of a
bad address; a peer that goes away or breaks the framing is a reconnection, counted in the feed's
`FeedStats`, not an exception.
"""
