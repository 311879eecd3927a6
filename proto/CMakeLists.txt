# The wire contract (topovox/v1/*.proto) lands with the service issue; nothing is built here yet.
