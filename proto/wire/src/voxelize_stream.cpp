// The Voxelize stream reader: the protocol's order (header, chunks and progress, summary) and its
// counts checked message by message while the chunks are decoded.
#include "topovox/wire/voxelize_stream.h"

#include <algorithm>
#include <string>
#include <utility>

#include "field_errors.h"
#include "topovox/wire/job.h"

namespace topovox::wire {

VoxelizeStreamReader::VoxelizeStreamReader(std::function<void(double)> on_progress)
    : on_progress_(std::move(on_progress)) {}

Status VoxelizeStreamReader::fail(const Status& status) {
  if (error_.ok()) error_ = status;
  return error_;
}

Status VoxelizeStreamReader::add(const v1::VoxelizeResponse& message) {
  if (!error_.ok()) return error_;
  if (got_summary_) return fail(invalid("a message after the summary"));
  if (message.has_header()) {
    if (got_header_) return fail(invalid("a second header"));
    Grid grid;
    if (Status s = grid_from_proto(message.header().grid(), &grid); !s.ok()) return fail(s);
    if (Status s =
            attributes_from_proto(message.header().attributes(), "header.attributes", &attributes_);
        !s.ok())
      return fail(s);
    if (expected_ && *expected_ != attributes_)
      return fail(invalid("header.attributes: the stream carries \"" +
                          attributes_name(attributes_) + "\" but \"" + attributes_name(*expected_) +
                          "\" was asked for (a server that predates attributes?)"));
    header_ = message.header();
    voxels_ = VoxelSet(grid);
    decoder_.emplace(voxels_, attributes_);
    got_header_ = true;
    return Status::Ok();
  }
  if (!got_header_) return fail(invalid("a message before the header"));
  if (message.has_chunk()) {
    ++chunks_;
    largest_chunk_payload_ = std::max(largest_chunk_payload_, chunk_payload_bytes(message.chunk()));
    if (Status s = decoder_->add(message.chunk()); !s.ok()) return fail(s);
  } else if (message.has_progress()) {
    ++progress_;
    if (on_progress_) on_progress_(message.progress().fraction());
  } else if (message.has_summary()) {
    summary_ = message.summary();
    got_summary_ = true;
  }
  return Status::Ok();
}

Status VoxelizeStreamReader::finish() {
  if (!error_.ok()) return error_;
  if (!got_summary_) return fail(invalid("the stream ended without a summary"));
  if (Status s = decoder_->finish(); !s.ok()) return fail(s);
  if (summary_.bricks() != decoder_->bricks())
    return fail(invalid("the summary counts " + std::to_string(summary_.bricks()) + " bricks but " +
                        std::to_string(decoder_->bricks()) + " were sent"));
  return Status::Ok();
}

}  // namespace topovox::wire
