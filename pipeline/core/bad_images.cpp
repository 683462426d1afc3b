#include "core/bad_images.h"

#include <algorithm>

#include "core/error.h"

namespace tbv {

BadImagePolicy bad_image_policy(const Config& config) {
  const std::string value = config.option<std::string>("images.bad_image");
  if (value == "fail_log") return BadImagePolicy::FailLog;
  if (value == "skip") return BadImagePolicy::Skip;
  fail(config.origin(), "key 'images.bad_image' must be fail_log or skip (got '{}')", value);
}

void SkippedImages::add(std::string path, std::string error) {
  const std::lock_guard lock(mutex_);
  images_.emplace_back(std::move(path), std::move(error));
}

std::size_t SkippedImages::count() const {
  const std::lock_guard lock(mutex_);
  return images_.size();
}

void SkippedImages::add_to_summary(nlohmann::json& summary) const {
  const std::lock_guard lock(mutex_);
  auto sorted = images_;
  std::sort(sorted.begin(), sorted.end());
  nlohmann::json listed = nlohmann::json::array();
  for (std::size_t i = 0; i < sorted.size() && i < kListed; ++i)
    listed.push_back({{"path", sorted[i].first}, {"error", sorted[i].second}});
  summary["images_bad"] = sorted.size();
  summary["bad_images"] = std::move(listed);
}

}  // namespace tbv
