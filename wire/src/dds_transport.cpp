#include "ariadne/wire/dds_transport.h"

#include <dds/dds.h>

#include <cctype>
#include <cstring>
#include <deque>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "ariadne/wire/frame.h"
#include "ariadne_dds.h"

namespace ariadne::wire {

namespace {

void check(dds_entity_t e, const std::string& what) {
  if (e < 0) throw std::runtime_error("Cyclone DDS: " + what + ": " + dds_strretcode(e));
}

// Topic names may hold letters, digits and underscores: anything else in a scene name becomes '_'.
std::string topicName(const std::string& scene, const char* direction, const char* stream) {
  std::string s = "ariadne_";
  for (char c : scene) s += (std::isalnum(static_cast<unsigned char>(c)) ? c : '_');
  return s + "_" + direction + "_" + stream;
}

struct Qos {
  dds_qos_t* q = dds_create_qos();
  ~Qos() { dds_delete_qos(q); }
};

// The QoS of each stream (docs/transports.md).
void streamQos(dds_qos_t* q, Stream s, const DdsSettings& cfg) {
  switch (s) {
    case Stream::Control:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 32);
      break;
    case Stream::Pose:
      dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
      dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 256);
      dds_qset_deadline(q, DDS_SECS(cfg.pose_deadline_s));
      dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, DDS_SECS(1));
      break;
    case Stream::Channel:
      dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
      dds_qset_durability(q, DDS_DURABILITY_TRANSIENT_LOCAL);
      dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 64);
      break;
  }
}

const char* streamName(Stream s) {
  switch (s) {
    case Stream::Control: return "control";
    case Stream::Pose: return "pose";
    case Stream::Channel: return "channel";
  }
  return "?";
}

// One side's DDS entities. `toServer` names the direction this side writes.
class DdsSide {
 public:
  DdsSide(const std::string& scene, const DdsSettings& cfg, bool server, std::uint64_t filter_client)
      : cfg_(cfg), filter_client_(filter_client) {
    participant_ = dds_create_participant(dds_domainid_t(cfg.domain), nullptr, nullptr);
    check(participant_, "participant on domain " + std::to_string(cfg.domain));
    waitset_ = dds_create_waitset(participant_);
    check(waitset_, "waitset");
    const char* out = server ? "to_client" : "to_server";
    const char* in = server ? "to_server" : "to_client";
    // Server → client carries all three streams; client → server control and pose.
    const Stream s2c[] = {Stream::Control, Stream::Pose, Stream::Channel};
    const Stream c2s[] = {Stream::Control, Stream::Pose};
    for (Stream s : server ? std::span<const Stream>(s2c) : std::span<const Stream>(c2s)) {
      const dds_entity_t t = dds_create_topic(participant_, &ariadne_dds_Datagram_desc,
                                              topicName(scene, out, streamName(s)).c_str(), nullptr, nullptr);
      check(t, "topic " + topicName(scene, out, streamName(s)));
      Qos q;
      streamQos(q.q, s, cfg);
      writers_[int(s)] = dds_create_writer(participant_, t, q.q, nullptr);
      check(writers_[int(s)], std::string("writer for ") + streamName(s));
    }
    for (Stream s : server ? std::span<const Stream>(c2s) : std::span<const Stream>(s2c)) {
      const dds_entity_t t = dds_create_topic(participant_, &ariadne_dds_Datagram_desc,
                                              topicName(scene, in, streamName(s)).c_str(), nullptr, nullptr);
      check(t, "topic " + topicName(scene, in, streamName(s)));
      if (!server && filter_client_ != 0)  // a client keeps only its own instances: others' cost it nothing
        dds_set_topic_filter_and_arg(t, &DdsSide::mine, &filter_client_);
      Qos q;
      streamQos(q.q, s, cfg);
      const dds_entity_t r = dds_create_reader(participant_, t, q.q, nullptr);
      check(r, std::string("reader for ") + streamName(s));
      const dds_entity_t cond = dds_create_readcondition(r, DDS_ANY_STATE);
      check(cond, "read condition");
      check(dds_waitset_attach(waitset_, cond, r), "waitset attach");
      readers_.push_back(r);
      if (s == Stream::Pose) pose_reader_ = r;
    }
  }
  ~DdsSide() { dds_delete(participant_); }

  // Waits for data; remembers which readers have it, so that only those are taken from.
  bool wait(double timeout_ms) {
    const dds_duration_t t = timeout_ms <= 0 ? 0 : dds_duration_t(timeout_ms * 1e6);
    const dds_return_t n = dds_waitset_wait(waitset_, triggered_, 4, t);
    triggered_count_ = n > 0 ? std::min<dds_return_t>(n, 4) : 0;
    return n > 0;
  }

  // Every waiting sample, as (client, bytes), oldest first per reader: from the readers the last
  // wait() saw triggered, or from all of them.
  template <class On>
  void takeAll(On&& on, std::size_t limit = std::size_t(-1)) {
    constexpr std::size_t kBatch = 64;
    void* samples[kBatch];
    dds_sample_info_t infos[kBatch];
    dds_entity_t which[4];
    std::size_t count = 0;
    if (triggered_count_ > 0) {
      for (dds_return_t i = 0; i < triggered_count_; ++i) which[count++] = dds_entity_t(triggered_[i]);
      triggered_count_ = 0;
    } else {
      for (dds_entity_t r : readers_) which[count++] = r;
    }
    std::size_t taken = 0;
    for (std::size_t i = 0; i < count && taken < limit; ++i) {
      const dds_entity_t r = which[i];
      for (;;) {
        std::memset(samples, 0, sizeof samples);
        const std::size_t want = std::min(kBatch, limit - taken);
        if (want == 0) break;
        const dds_return_t n = dds_take(r, samples, infos, want, std::uint32_t(want));
        if (n <= 0) break;
        for (dds_return_t k = 0; k < n; ++k) {
          if (!infos[k].valid_data) continue;
          const auto* d = static_cast<const ariadne_dds_Datagram*>(samples[k]);
          on(d->client, std::span<const std::uint8_t>(d->bytes._buffer, d->bytes._length));
        }
        dds_return_loan(r, samples, n);
        taken += std::size_t(n);
        if (std::size_t(n) < want) break;
      }
    }
  }

  void write(Stream s, std::uint64_t client, std::span<const std::uint8_t> bytes) {
    const dds_entity_t w = writers_[int(s)];
    if (w <= 0) return;
    ariadne_dds_Datagram d{};
    d.client = client;
    d.bytes._length = d.bytes._maximum = std::uint32_t(bytes.size());
    d.bytes._buffer = const_cast<std::uint8_t*>(bytes.data());
    d.bytes._release = false;
    dds_write(w, &d);
  }

  // Unregisters the client's instance on every writer, so the history kept for it is freed.
  void unregister(std::uint64_t client) {
    ariadne_dds_Datagram key{};
    key.client = client;
    for (dds_entity_t w : writers_)
      if (w > 0) dds_unregister_instance(w, &key);
  }

  bool matched(Stream s, double timeout_ms) {
    const dds_entity_t w = writers_[int(s)];
    if (w <= 0) return false;
    const auto until = dds_time() + dds_duration_t(timeout_ms * 1e6);
    for (;;) {
      dds_publication_matched_status_t st{};
      if (dds_get_publication_matched_status(w, &st) == DDS_RETCODE_OK && st.current_count > 0) return true;
      if (dds_time() >= until) return false;
      dds_sleepfor(DDS_MSECS(5));
    }
  }

  std::uint64_t deadlineMisses() const {
    dds_requested_deadline_missed_status_t st{};
    if (pose_reader_ > 0 && dds_get_requested_deadline_missed_status(pose_reader_, &st) == DDS_RETCODE_OK)
      misses_ += st.total_count_change;
    return misses_;
  }

 private:
  static bool mine(const void* sample, void* arg) {
    return static_cast<const ariadne_dds_Datagram*>(sample)->client == *static_cast<const std::uint64_t*>(arg);
  }
  DdsSettings cfg_;
  std::uint64_t filter_client_;
  dds_entity_t participant_ = 0, waitset_ = 0, pose_reader_ = 0;
  dds_entity_t writers_[3] = {0, 0, 0};
  std::vector<dds_entity_t> readers_;
  mutable std::uint64_t misses_ = 0;
  dds_attach_t triggered_[4] = {};
  dds_return_t triggered_count_ = 0;
};

class DdsServer final : public ServerTransport {
 public:
  DdsServer(const std::string& scene, const DdsSettings& s) : side_(scene, s, true, 0), scene_(scene), cfg_(s) {}
  void receive(int timeout_ms, const std::function<void(std::span<const std::uint8_t>, PeerId)>& on) override {
    releasePassing(false);
    if (!side_.wait(timeout_ms)) return;
    side_.takeAll([&](std::uint64_t client, std::span<const std::uint8_t> bytes) { on(bytes, client); },
                  std::size_t(kMaxDrain));
  }
  PeerId adopt(PeerId peer) override {
    adopted_.insert(peer);
    return peer;
  }
  void forget(PeerId peer) override {
    adopted_.erase(peer);
    side_.unregister(peer);
  }
  void send(PeerId peer, Stream stream, std::span<const std::uint8_t> d) override {
    if (!adopted_.count(peer)) {  // an answer to a client without a session: its instance goes later
      passing_.emplace_back(dds_time(), peer);
      if (passing_.size() > kMaxPassing) releasePassing(true);
    }
    side_.write(stream, peer, d);
  }
  std::string peerName(PeerId peer) const override {
    char b[32];
    std::snprintf(b, sizeof b, "dds client %016llx", static_cast<unsigned long long>(peer));
    return b;
  }
  std::string describe() const override { return "dds domain " + std::to_string(cfg_.domain) + " scene " + scene_; }
  TransportStats stats() const override { return {0, side_.deadlineMisses(), {}}; }

 private:
  // Instances written for clients without a session are unregistered a few seconds later (the
  // reliable answer has long been delivered by then), or at once beyond kMaxPassing of them, so
  // that Hellos from any number of client keys leave no history behind.
  void releasePassing(bool oldest) {
    const dds_time_t now = dds_time();
    while (!passing_.empty() && (oldest || now - passing_.front().first > DDS_SECS(5))) {
      if (!adopted_.count(passing_.front().second)) side_.unregister(passing_.front().second);
      passing_.pop_front();
      oldest = false;
    }
  }
  static constexpr std::size_t kMaxPassing = 1024;
  DdsSide side_;
  std::string scene_;
  DdsSettings cfg_;
  std::unordered_set<PeerId> adopted_;
  std::deque<std::pair<dds_time_t, PeerId>> passing_;
};

std::uint64_t randomClientId() {
  const auto n = randomNonce();
  std::uint64_t id = 0;
  std::memcpy(&id, n.data(), sizeof id);
  return id ? id : 1;
}

class DdsClient final : public ClientTransport {
 public:
  DdsClient(const std::string& scene, const DdsSettings& s)
      : id_(randomClientId()), side_(scene, s, false, id_), scene_(scene), cfg_(s) {}
  bool wait(double timeout_ms) override {
    if (!queue_.empty()) return true;
    return side_.wait(timeout_ms);
  }
  // The oldest waiting datagram into buf, taken from the readers one at a time: the common case
  // (one answer waiting) copies once and allocates nothing.
  std::size_t receive(std::span<std::uint8_t> buf) override {
    if (queue_.empty()) fill();
    if (queue_.empty()) return 0;
    const auto& d = queue_.front();
    const std::size_t n = std::min(buf.size(), d.size());
    std::memcpy(buf.data(), d.data(), n);
    queue_.pop_front();
    return n;
  }
  void send(Stream stream, std::span<const std::uint8_t> d) override { side_.write(stream, id_, d); }
  std::string describe() const override { return "dds domain " + std::to_string(cfg_.domain) + " scene " + scene_; }
  bool ready(double timeout_ms) override { return side_.matched(Stream::Control, timeout_ms); }
  TransportStats stats() const override { return {0, side_.deadlineMisses(), {}}; }

 private:
  void fill() {
    side_.takeAll(
        [&](std::uint64_t, std::span<const std::uint8_t> bytes) { queue_.emplace_back(bytes.begin(), bytes.end()); });
  }
  std::uint64_t id_;
  DdsSide side_;
  std::string scene_;
  DdsSettings cfg_;
  std::deque<std::vector<std::uint8_t>> queue_;
};

// N client sessions on one participant (the link test): each member writes and reads under its
// own client key; one reader per stream takes every member's samples, demultiplexed by key.
class DdsGroup final : public ClientGroup {
 public:
  DdsGroup(const std::string& scene, const DdsSettings& s, std::size_t n)
      : side_(scene, s, false, 0), scene_(scene), cfg_(s) {
    for (std::size_t i = 0; i < n; ++i) {
      std::uint64_t id = randomClientId();
      while (member_.count(id)) id = randomClientId();
      ids_.push_back(id);
      member_[id] = i;
    }
  }
  std::size_t size() const override { return ids_.size(); }
  void receive(double timeout_ms, const std::function<void(std::size_t, std::span<const std::uint8_t>)>& on) override {
    if (!side_.wait(timeout_ms)) return;
    side_.takeAll(
        [&](std::uint64_t client, std::span<const std::uint8_t> bytes) {
          if (auto it = member_.find(client); it != member_.end()) on(it->second, bytes);
        },
        std::size_t(kMaxDrain));
  }
  void send(std::size_t member, Stream stream, std::span<const std::uint8_t> d) override {
    if (member < ids_.size()) side_.write(stream, ids_[member], d);
  }
  std::string describe() const override { return "dds domain " + std::to_string(cfg_.domain) + " scene " + scene_; }
  bool ready(double timeout_ms) override { return side_.matched(Stream::Control, timeout_ms); }

 private:
  DdsSide side_;
  std::string scene_;
  DdsSettings cfg_;
  std::vector<std::uint64_t> ids_;
  std::unordered_map<std::uint64_t, std::size_t> member_;
};

}  // namespace

std::unique_ptr<ClientGroup> makeDdsClientGroup(const std::string& scene, const DdsSettings& s, std::size_t n) {
  return std::make_unique<DdsGroup>(scene, s, n);
}

std::unique_ptr<ServerTransport> makeDdsServer(const std::string& scene, const DdsSettings& s) {
  return std::make_unique<DdsServer>(scene, s);
}
std::unique_ptr<ClientTransport> makeDdsClient(const std::string& scene, const DdsSettings& s) {
  return std::make_unique<DdsClient>(scene, s);
}

}  // namespace ariadne::wire
