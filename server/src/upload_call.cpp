// The UploadScene call: a serialized Scene received in pieces (bounded per scene and over all
// uploads in progress), then parsed, validated and kept in the scene cache under its content
// hash, off the reactor.
#include <memory>
#include <string>

#include "service.h"
#include "topovox/wire/content_hash.h"
#include "topovox/wire/grpc_status.h"
#include "topovox/wire/scene.h"

namespace topovox::service {

namespace {

class UploadCall final : public grpc::ServerReadReactor<v1::UploadSceneRequest> {
 public:
  UploadCall(VoxelizerService* service, v1::UploadSceneResponse* response)
      : service_(service), response_(response), arrived_(Clock::now()) {
    id_ = service_->next_id();
    if (service_->draining()) {
      done({grpc::StatusCode::UNAVAILABLE, "the server is draining"});
      return;
    }
    StartRead(&part_);
  }
  void OnReadDone(bool ok) override {
    if (ok) {
      const uint64_t part = part_.scene_part().size();
      if (bytes_.size() + part > service_->config().max_scene_bytes) {
        const Status s{StatusCode::kResourceExhausted,
                       "scene_part: the scene exceeds the server's limit of " +
                           std::to_string(service_->config().max_scene_bytes) +
                           " bytes (--max-scene-mib)"};
        done(wire::to_grpc(s));
        return;
      }
      if (!service_->reserve_upload(part)) {
        const Status s{StatusCode::kResourceExhausted,
                       "scene_part: the uploads in progress would exceed the server's scene "
                       "cache (--cache-mib); retry later"};
        done(wire::to_grpc(s));
        return;
      }
      reserved_ += part;
      bytes_ += part_.scene_part();
      ++parts_;
      StartRead(&part_);
      return;
    }
    // The client finished sending (or went away): parse and validate off the reactor.
    service_->spawn([this] {
      std::string id;
      const Status s = guarded([&]() -> Status {
        v1::Scene scene;
        if (!scene.ParseFromString(bytes_))
          return {StatusCode::kInvalidArgument, "scene_part: the " + std::to_string(bytes_.size()) +
                                                    " bytes received in " + std::to_string(parts_) +
                                                    " parts are not a serialized topovox.v1.Scene"};
        auto data = std::make_shared<wire::SceneData>();
        if (Status v = wire::scene_from_proto(scene, service_->config().max_triangles, data.get());
            !v.ok())
          return v;
        id = wire::content_hash(bytes_);
        if (!service_->cache().put(id, data))
          return {StatusCode::kResourceExhausted,
                  "scene: " + std::to_string(data->bytes) +
                      " bytes of geometry exceed the server's scene cache (--cache-mib)"};
        response_->set_scene_id(id);
        response_->set_triangles(data->primitives);
        response_->set_bytes(bytes_.size());
        return Status::Ok();
      });
      done(wire::to_grpc(s));
    });
  }
  void OnDone() override { delete this; }

 private:
  void done(const grpc::Status& g) {
    service_->release_upload(reserved_);
    reserved_ = 0;
    service_->log().line(
        request_line("UploadScene", id_,
                     "bytes=" + std::to_string(bytes_.size()) + " parts=" + std::to_string(parts_) +
                         " scene=" + (response_->scene_id().empty() ? "-" : response_->scene_id()) +
                         " primitives=" + std::to_string(response_->triangles()),
                     arrived_, g));
    Finish(g);
  }

  VoxelizerService* service_;
  v1::UploadSceneResponse* response_;
  Clock::time_point arrived_;
  uint64_t id_ = 0;
  v1::UploadSceneRequest part_;
  std::string bytes_;
  uint64_t parts_ = 0;
  uint64_t reserved_ = 0;  // bytes counted in the service's upload bound
};

}  // namespace

grpc::ServerReadReactor<v1::UploadSceneRequest>* VoxelizerService::UploadScene(
    grpc::CallbackServerContext*, v1::UploadSceneResponse* response) {
  return new UploadCall(this, response);
}

}  // namespace topovox::service
