#include "dqn/checkpoint.h"

#include <stdexcept>

#include <fmt/format.h>
#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "core/files.h"

namespace chdqn {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kFormat = 1;

json to_json(const EpisodeAccumulator& e) {
  return {{"ret", e.ret},           {"shaped_ret", e.shaped_ret}, {"length", e.length},
          {"loss_sum", e.loss_sum}, {"loss_count", e.loss_count}, {"q_sum", e.q_sum},
          {"q_count", e.q_count},   {"clamped", e.clamped},       {"entries", e.entries}};
}

EpisodeAccumulator episode_from_json(const json& j) {
  return {j.at("ret"),   j.at("shaped_ret"), j.at("length"),  j.at("loss_sum"), j.at("loss_count"),
          j.at("q_sum"), j.at("q_count"),    j.at("clamped"), j.at("entries")};
}

json meta_json(const MemberCheckpoint& c) {
  json rng = json::array();
  for (const auto& s : c.rng) rng.push_back(std::vector<uint64_t>(s.begin(), s.end()));
  json h = {{"returns", c.history.returns},
            {"best_avg", c.history.best_avg},
            {"wall_s", c.history.wall_s},
            {"last_eval_episode", c.history.last_eval_episode}};
  h["solved_at_episode"] =
      c.history.solved_at_episode ? json(*c.history.solved_at_episode) : json();
  h["last_eval"] = c.history.last_eval ? json(*c.history.last_eval) : json();
  return {{"format", kFormat},
          {"fingerprint", c.fingerprint},
          {"global_step", c.global_step},
          {"gradient_updates", c.gradient_updates},
          {"adam_steps", c.adam_steps},
          {"replay_size", c.replay_size},
          {"replay_position", c.replay_position},
          {"rng", rng},
          {"env_state", c.env_state},
          {"env_elapsed", c.env_elapsed},
          {"obs", c.obs},
          {"phi", c.phi},
          {"height", c.height},
          {"episode", to_json(c.episode)},
          {"history", h},
          {"curve_bytes", c.curve_bytes},
          {"eval_bytes", c.eval_bytes}};
}

}  // namespace

void save_checkpoint(const fs::path& run_dir, const MemberCheckpoint& c) {
  torch::serialize::OutputArchive archive;
  archive.write("meta", c10::IValue(meta_json(c).dump()));
  const auto put = [&](const char* key, const torch::Tensor& t) {
    archive.write(key, t.contiguous());
  };
  put("policy", c.policy);
  put("target", c.target);
  put("adam_m", c.adam_m);
  put("adam_v", c.adam_v);
  put("replay_phi", c.replay_phi);
  put("replay_next_phi", c.replay_next_phi);
  put("replay_action", c.replay_action);
  put("replay_reward", c.replay_reward);
  put("replay_terminated", c.replay_terminated);
  const fs::path tmp = run_dir / "checkpoint.pt.tmp";
  archive.save_to(tmp.string());
  fsync_path(tmp);
  const fs::path cur = run_dir / "checkpoint.pt";
  if (fs::exists(cur)) atomic_rename(cur, run_dir / "checkpoint.prev.pt");
  atomic_rename(tmp, cur);
}

std::vector<fs::path> checkpoint_files(const fs::path& run_dir) {
  std::vector<fs::path> out;
  for (const char* name : {"checkpoint.pt", "checkpoint.prev.pt"}) {
    if (fs::exists(run_dir / name)) out.push_back(run_dir / name);
  }
  return out;
}

namespace {

json read_meta(torch::serialize::InputArchive& archive, const fs::path& file) {
  c10::IValue meta;
  if (!archive.try_read("meta", meta) || !meta.isString()) {
    throw std::runtime_error(
        fmt::format("{}: not a chdqn checkpoint (no meta record)", file.string()));
  }
  json j = json::parse(meta.toStringRef());
  if (j.at("format").get<int>() != kFormat) {
    throw std::runtime_error(fmt::format("{}: checkpoint format {} is not supported", file.string(),
                                         j.at("format").get<int>()));
  }
  return j;
}

}  // namespace

MemberCheckpoint load_checkpoint(const fs::path& file) {
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(file.string());
    const json j = read_meta(archive, file);
    MemberCheckpoint c;
    c.fingerprint = j.at("fingerprint");
    c.global_step = j.at("global_step");
    c.gradient_updates = j.at("gradient_updates");
    c.adam_steps = j.at("adam_steps");
    c.replay_size = j.at("replay_size");
    c.replay_position = j.at("replay_position");
    for (std::size_t i = 0; i < c.rng.size(); ++i) {
      const auto words = j.at("rng").at(i).get<std::vector<uint64_t>>();
      if (words.size() != 4) throw std::runtime_error("bad rng state");
      std::copy(words.begin(), words.end(), c.rng[i].begin());
    }
    c.env_state = j.at("env_state").get<std::vector<double>>();
    c.env_elapsed = j.at("env_elapsed");
    c.obs = j.at("obs").get<std::vector<float>>();
    c.phi = j.at("phi").get<std::vector<float>>();
    c.height = j.at("height");
    c.episode = episode_from_json(j.at("episode"));
    const json& h = j.at("history");
    c.history.returns = h.at("returns").get<std::vector<double>>();
    c.history.best_avg = h.at("best_avg");
    c.history.wall_s = h.at("wall_s");
    c.history.last_eval_episode = h.at("last_eval_episode");
    if (!h.at("solved_at_episode").is_null())
      c.history.solved_at_episode = h.at("solved_at_episode").get<int64_t>();
    if (!h.at("last_eval").is_null()) c.history.last_eval = h.at("last_eval").get<double>();
    c.curve_bytes = j.at("curve_bytes");
    c.eval_bytes = j.at("eval_bytes");
    const auto get = [&](const char* key) {
      torch::Tensor t;
      archive.read(key, t);
      return t;
    };
    c.policy = get("policy");
    c.target = get("target");
    c.adam_m = get("adam_m");
    c.adam_v = get("adam_v");
    c.replay_phi = get("replay_phi");
    c.replay_next_phi = get("replay_next_phi");
    c.replay_action = get("replay_action");
    c.replay_reward = get("replay_reward");
    c.replay_terminated = get("replay_terminated");
    return c;
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    if (what.rfind(file.string(), 0) == 0) throw;
    throw std::runtime_error(
        fmt::format("{}: corrupt checkpoint: {}", file.string(), what.substr(0, 300)));
  } catch (const std::exception& e) {
    throw std::runtime_error(fmt::format("{}: corrupt checkpoint: {}", file.string(),
                                         std::string(e.what()).substr(0, 300)));
  }
}

CheckpointInfo checkpoint_info(const fs::path& file) {
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(file.string());
    const json meta = read_meta(archive, file);
    return {meta.at("global_step").get<int64_t>(), meta.at("fingerprint").get<std::string>()};
  } catch (const std::exception& e) {
    const std::string what = e.what();
    if (what.rfind(file.string(), 0) == 0) throw;
    throw std::runtime_error(
        fmt::format("{}: corrupt checkpoint: {}", file.string(), what.substr(0, 300)));
  }
}

}  // namespace chdqn
