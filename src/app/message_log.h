#pragma once
// What the painter tells the user: errors never crash the window, they land here and the window shows them.

#include <chrono>
#include <string>
#include <vector>

namespace scanpaint::app {

enum class MessageLevel { info, warning, error };

struct Message {
  MessageLevel level = MessageLevel::info;
  std::string text;
  std::chrono::steady_clock::time_point when;
};

class MessageLog {
 public:
  void info(std::string text) { add(MessageLevel::info, std::move(text)); }
  void warning(std::string text) { add(MessageLevel::warning, std::move(text)); }
  void error(std::string text) { add(MessageLevel::error, std::move(text)); }
  void add(MessageLevel level, std::string text) {
    messages_.push_back({level, std::move(text), std::chrono::steady_clock::now()});
    if (messages_.size() > kKeep) messages_.erase(messages_.begin());
  }
  const std::vector<Message>& messages() const { return messages_; }
  //! The newest error, or nullptr.
  const Message* last_error() const {
    for (auto it = messages_.rbegin(); it != messages_.rend(); ++it)
      if (it->level == MessageLevel::error) return &*it;
    return nullptr;
  }
  std::size_t error_count() const {
    std::size_t n = 0;
    for (const Message& m : messages_) n += m.level == MessageLevel::error;
    return n;
  }
  void clear() { messages_.clear(); }

 private:
  static constexpr std::size_t kKeep = 200;
  std::vector<Message> messages_;
};

}  // namespace scanpaint::app
