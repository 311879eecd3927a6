// The UploadScene call: a serialized Scene received in pieces (bounded per scene and over all
// uploads in progress, and in how long it may send nothing), then, under a job slot and within
// the job's memory budget, parsed, validated and kept in the scene cache under its content hash,
// off the reactor.
#include <memory>
#include <string>

#include "raw_request.h"
#include "service.h"
#include "topovox/wire/content_hash.h"
#include "topovox/wire/grpc_status.h"
#include "topovox/wire/parse.h"
#include "topovox/wire/scene.h"
#include "tsan_handoff.h"

namespace topovox::service {

namespace {

class UploadCall final : public grpc::ServerReadReactor<grpc::ByteBuffer> {
 public:
  UploadCall(VoxelizerService* service, grpc::CallbackServerContext* context,
             grpc::ByteBuffer* response)
      : service_(service), context_(context), response_(response), arrived_(Clock::now()) {
    // The token gate first (it logs its refusals): nothing is read for a refused call.
    if (grpc::Status refused = service_->authenticate(*context_, "UploadScene", &caller_);
        !refused.ok()) {
      Finish(refused);
      return;
    }
    id_ = service_->next_id();
    if (caller_.limits.max_upload_bytes == 0) {
      service_->count_permission_denied();
      done({grpc::StatusCode::PERMISSION_DENIED,
            "UploadScene: this token may not upload scenes (max_upload_mib=0); send the scene "
            "inline in the request"});
      return;
    }
    if (service_->draining()) {
      done({grpc::StatusCode::UNAVAILABLE, "the server is draining"});
      return;
    }
    service_->uploads().watch(id_, [this] {
      stalled_ = true;
      context_->TryCancel();
    });
    StartRead(&part_);
  }

  void OnReadDone(bool ok) override {
    if (ok) {
      service_->uploads().touch(id_);
      if (Status s = add_part(); !s.ok()) {
        service_->uploads().forget(id_);
        done(wire::to_grpc(s));
        return;
      }
      StartRead(&part_);
      return;
    }
    // The client finished sending, or the call was cancelled (by the client or a stall).
    service_->uploads().forget(id_);
    if (stalled_) {
      done(wire::to_grpc({StatusCode::kResourceExhausted,
                          "scene_part: the client sent nothing for " +
                              std::to_string(int64_t(service_->config().max_stall_seconds)) +
                              " s (--max-stall-seconds); the upload was ended"}));
      return;
    }
    if (context_->IsCancelled()) {
      done({grpc::StatusCode::CANCELLED, "the upload was cancelled"});
      return;
    }
    if (grpc::Status admitted = service_->enqueue(); !admitted.ok()) {
      done(admitted);
      return;
    }
    service_->spawn([this] { parse_and_keep(); });
  }
  void OnDone() override { delete this; }

 private:
  // One received piece: a valid UploadSceneRequest within the scene's, the token's and the
  // uploads' bounds.
  Status add_part() {
    v1::UploadSceneRequest piece;
    if (Status s =
            RawRequest(&part_).parse(service_->config().max_message_bytes * 2 + 4096, &piece);
        !s.ok())
      return s;
    const uint64_t part = piece.scene_part().size();
    if (bytes_.size() + part > service_->config().max_scene_bytes)
      return {StatusCode::kResourceExhausted,
              "scene_part: the scene exceeds the server's limit of " +
                  std::to_string(service_->config().max_scene_bytes) + " bytes (--max-scene-mib)"};
    if (Status s = reserve_for_token(part); !s.ok()) return s;
    if (!service_->reserve_upload(part))
      return {StatusCode::kResourceExhausted,
              "scene_part: the uploads in progress would exceed the server's scene cache "
              "(--cache-mib); retry later"};
    reserved_ += part;
    bytes_ += piece.scene_part();
    received_ += part;
    ++parts_;
    return Status::Ok();
  }

  // The token's uploads in progress together stay within its max_upload_mib (its scenes already
  // in the cache make room when a new one is kept, see SceneCache::put).
  Status reserve_for_token(uint64_t part) {
    if (!caller_.usage) return Status::Ok();
    const uint64_t limit = caller_.limits.max_upload_bytes;
    if (!add_within(caller_.usage->uploading, part, limit)) {
      service_->count_token_limited();
      return {StatusCode::kResourceExhausted,
              "scene_part: max_upload_mib: this token's uploads in progress would pass its limit "
              "of " +
                  std::to_string(limit >> 20) + " MiB"};
    }
    token_reserved_ += part;
    return Status::Ok();
  }

  void release_token_reservation() {
    if (caller_.usage) caller_.usage->uploading -= token_reserved_;
    token_reserved_ = 0;
  }

  // On a worker: waits for a job slot (stoppable by drain and shutdown), then parses.
  void parse_and_keep() {
    const Clock::time_point deadline =
        job_deadline(*context_, arrived_, service_->config().max_job_seconds);
    token_.set_deadline(deadline);
    service_->register_stop(id_, [this] { token_.cancel(); });
    grpc::Status status = service_->acquire_slot(arrived_, deadline);
    if (status.ok()) {
      status = wire::to_grpc(guarded([&] { return parse_validate_cache(); }));
      service_->slots().release();
    }
    service_->unregister_stop(id_);
    done(status);
  }

  // The bytes as a Scene (the parse within the job's memory budget), through the scene gate
  // (with the parsed message held meanwhile), into the cache.
  Status parse_validate_cache() {
    const ServerConfig& cfg = service_->config();
    v1::Scene scene;
    uint64_t parsed_bytes = 0;
    Status s = wire::parse_within_budget(bytes_, cfg.memory_budget, "--memory-budget-mib", &scene,
                                         &parsed_bytes);
    // The id only of bytes that are a scene (a refused upload costs no hash of up to 1 GiB).
    const std::string id = s.ok() ? wire::content_hash(bytes_) : std::string();
    std::string().swap(bytes_);  // parsed (or refused): the raw bytes are not needed any more
    service_->release_upload(reserved_);
    reserved_ = 0;
    release_token_reservation();
    if (s.code() == StatusCode::kInvalidArgument)
      return {StatusCode::kInvalidArgument, "scene_part: the " + std::to_string(received_) +
                                                " bytes received in " + std::to_string(parts_) +
                                                " parts are not a serialized topovox.v1.Scene"};
    if (!s.ok()) return s;
    auto data = std::make_shared<wire::SceneData>();
    if (Status v =
            wire::scene_from_proto(scene, scene_limits(cfg, parsed_bytes, &token_), data.get());
        !v.ok())
      return v;
    const uint64_t limit = caller_.limits.max_upload_bytes;
    if (!service_->cache().put(service_->scene_key(caller_, id), caller_.name, data, limit)) {
      if (data->bytes <= limit)
        return {StatusCode::kResourceExhausted,
                "scene: " + std::to_string(data->bytes) +
                    " bytes of geometry exceed the server's scene cache (--cache-mib)"};
      service_->count_token_limited();
      return {StatusCode::kResourceExhausted,
              "scene: max_upload_mib: " + std::to_string(data->bytes) +
                  " bytes of geometry exceed this token's limit of " + std::to_string(limit >> 20) +
                  " MiB"};
    }
    scene_id_ = id;
    triangles_ = data->primitives;
    return Status::Ok();
  }

  void done(const grpc::Status& g) {
    service_->release_upload(reserved_);
    reserved_ = 0;
    release_token_reservation();
    service_->log().line(
        request_line("UploadScene", id_,
                     "bytes=" + std::to_string(received_) + " parts=" + std::to_string(parts_) +
                         " scene=" + (scene_id_.empty() ? "-" : scene_id_) +
                         " primitives=" + std::to_string(triangles_) + caller_.log_field(),
                     arrived_, g));
    if (g.ok()) {
      v1::UploadSceneResponse r;
      r.set_scene_id(scene_id_);
      r.set_triangles(triangles_);
      r.set_bytes(received_);
      bool own = false;
      (void)grpc::SerializationTraits<v1::UploadSceneResponse>::Serialize(r, response_, &own);
    }
    Finish(g);
  }

  VoxelizerService* service_;
  grpc::CallbackServerContext* context_;
  grpc::ByteBuffer* response_;
  Clock::time_point arrived_;
  uint64_t id_ = 0;
  grpc::ByteBuffer part_;
  std::string bytes_;
  uint64_t parts_ = 0, received_ = 0;
  uint64_t reserved_ = 0;  // bytes counted in the service's upload bound
  Caller caller_;
  uint64_t token_reserved_ = 0;  // bytes counted in the token's uploads in progress
  std::atomic<bool> stalled_{false};
  CancelToken token_;
  std::string scene_id_;
  uint64_t triangles_ = 0;
};

}  // namespace

grpc::ServerReadReactor<grpc::ByteBuffer>* VoxelizerService::UploadScene(
    grpc::CallbackServerContext* context, grpc::ByteBuffer* response) {
  received_from_grpc(this);
  return new UploadCall(this, context, response);
}

}  // namespace topovox::service
