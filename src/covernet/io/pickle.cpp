#include "covernet/io/pickle.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <map>
#include <optional>

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::io {

double PickleValue::number() const {
  if (const auto* d = std::get_if<double>(&value)) return *d;
  return static_cast<double>(std::get<std::int64_t>(value));
}

namespace {

// The opcodes of pickle protocols 0-4 that a nested list of numbers can use.
enum Op : unsigned char {
  kMark = '(',
  kStop = '.',
  kBinFloat = 'G',
  kBinInt = 'J',
  kBinInt1 = 'K',
  kBinInt2 = 'M',
  kAppend = 'a',
  kAppends = 'e',
  kList = 'l',
  kEmptyList = ']',
  kTuple = 't',
  kEmptyTuple = ')',
  kBinGet = 'h',
  kLongBinGet = 'j',
  kBinPut = 'q',
  kLongBinPut = 'r',
  kProto = 0x80,
  kTuple1 = 0x85,
  kTuple2 = 0x86,
  kTuple3 = 0x87,
  kFrame = 0x95,
  kMemoize = 0x94,
};

class Reader {
 public:
  Reader(std::string_view bytes, const std::string& where) : bytes_(bytes), where_(where) {}

  std::shared_ptr<PickleValue> run() {
    while (true) {
      const std::size_t at = pos_;
      const auto op = static_cast<unsigned char>(take(1)[0]);
      switch (op) {
        case kProto: {
          const auto version = static_cast<unsigned char>(take(1)[0]);
          if (version > 5) fail(at, "unsupported pickle protocol " + std::to_string(version));
          break;
        }
        case kFrame: take(8); break;  // framing only groups bytes; nothing to build
        case kStop: {
          if (stack_.size() != 1 || !marks_.empty()) fail(at, "STOP with a malformed stack");
          if (pos_ != bytes_.size()) fail(pos_, "trailing bytes after STOP");
          return stack_.back();
        }
        case kMark: marks_.push_back(stack_.size()); break;
        case kEmptyList:
        case kEmptyTuple: push(PickleList{}); break;
        case kList:
        case kTuple: push(adopt(at, pop_to_mark(at))); break;
        case kTuple1:
        case kTuple2:
        case kTuple3: {
          const std::size_t n = op - kTuple1 + 1;
          if (available() < n) fail(at, "TUPLE on a short stack");
          PickleList items(stack_.end() - static_cast<std::ptrdiff_t>(n), stack_.end());
          stack_.resize(stack_.size() - n);
          push(adopt(at, std::move(items)));
          break;
        }
        case kAppend: {
          if (available() < 2) fail(at, "APPEND on a short stack");
          auto item = stack_.back();
          stack_.pop_back();
          PickleList one{std::move(item)};
          append_to_top(at, one);
          break;
        }
        case kAppends: {
          PickleList items = pop_to_mark(at);
          if (stack_.empty()) fail(at, "APPENDS with no list");
          append_to_top(at, items);
          break;
        }
        case kBinFloat: {
          // Big-endian IEEE 754 double.
          std::uint64_t bits = 0;
          for (unsigned char c : take(8)) bits = (bits << 8) | c;
          push_number(std::bit_cast<double>(bits));
          break;
        }
        case kBinInt: push_number(static_cast<std::int64_t>(
                          static_cast<std::int32_t>(little_endian(take(4))))); break;
        case kBinInt1: push_number(static_cast<std::int64_t>(little_endian(take(1)))); break;
        case kBinInt2: push_number(static_cast<std::int64_t>(little_endian(take(2)))); break;
        case kBinPut: memo_put(at, little_endian(take(1))); break;
        case kLongBinPut: memo_put(at, little_endian(take(4))); break;
        case kMemoize: memo_put(at, memo_.size()); break;
        case kBinGet: memo_get(at, little_endian(take(1))); break;
        case kLongBinGet: memo_get(at, little_endian(take(4))); break;
        default: {
          char hex[8];
          std::snprintf(hex, sizeof hex, "0x%02x", op);
          const bool printable = op >= 0x20 && op < 0x7f;
          fail(at, std::string("unsupported pickle opcode ") + hex +
                       (printable ? std::string(" ('") + static_cast<char>(op) + "')" : "") +
                       "; only nested lists of numbers are read");
        }
      }
    }
  }

 private:
  [[noreturn]] void fail(std::size_t at, const std::string& what) const {
    throw InputError(located(where_, "byte " + std::to_string(at) + ": " + what));
  }
  std::string_view take(std::size_t n) {
    if (pos_ + n > bytes_.size()) fail(pos_, "truncated pickle (no STOP)");
    const std::string_view s = bytes_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  static std::uint64_t little_endian(std::string_view s) {
    std::uint64_t v = 0;
    for (std::size_t i = s.size(); i-- > 0;) v = (v << 8) | static_cast<unsigned char>(s[i]);
    return v;
  }
  void push(PickleList list) {
    auto node = std::make_shared<PickleValue>();
    node->height = height_over(list);
    node->value = std::move(list);
    stack_.push_back(std::move(node));
  }
  template <typename N>
  void push_number(N n) {
    auto node = std::make_shared<PickleValue>();
    node->value = n;
    stack_.push_back(std::move(node));
  }
  PickleList pop_to_mark(std::size_t at) {
    if (marks_.empty()) fail(at, "no MARK on the stack");
    const std::size_t mark = marks_.back();
    marks_.pop_back();
    if (mark > stack_.size()) fail(at, "the stack was consumed below its MARK");
    PickleList items(stack_.begin() + static_cast<std::ptrdiff_t>(mark), stack_.end());
    stack_.resize(mark);
    return items;
  }
  // Attaches `items` to a new list: they are frozen, and its height follows theirs.
  PickleList adopt(std::size_t at, PickleList items) {
    for (const auto& item : items) attach(at, *item);
    return items;
  }
  void attach(std::size_t at, PickleValue& child) {
    child.frozen = true;
    if (child.height + 1 > kMaxPickleDepth) {
      fail(at, "lists nested deeper than " + std::to_string(kMaxPickleDepth));
    }
  }
  static int height_over(const PickleList& items) {
    int h = 0;
    for (const auto& item : items) h = std::max(h, item->height + 1);
    return h;
  }
  void append_to_top(std::size_t at, const PickleList& items) {
    PickleValue& top = *stack_.back();
    if (!top.is_list()) fail(at, "append to something that is not a list");
    if (top.frozen) fail(at, "append to a list that is already part of another (a cycle?)");
    for (const auto& item : items) {
      if (item.get() == &top) fail(at, "a list appended to itself");
      attach(at, *item);
    }
    auto& list = std::get<PickleList>(top.value);
    list.insert(list.end(), items.begin(), items.end());
    top.height = std::max(top.height, height_over(items));
  }
  // Items above the newest MARK: what an opcode may consume (as in Python's unpickler,
  // where MARK starts a fresh stack).
  std::size_t available() const {
    return stack_.size() - (marks_.empty() ? 0 : marks_.back());
  }
  void memo_put(std::size_t at, std::uint64_t key) {
    if (available() == 0) fail(at, "memo store on an empty stack");
    memo_[key] = stack_.back();
  }
  void memo_get(std::size_t at, std::uint64_t key) {
    const auto it = memo_.find(key);
    if (it == memo_.end()) fail(at, "memo key " + std::to_string(key) + " was never stored");
    stack_.push_back(it->second);
  }

  std::string_view bytes_;
  const std::string& where_;
  std::size_t pos_ = 0;
  std::vector<std::shared_ptr<PickleValue>> stack_;
  std::vector<std::size_t> marks_;
  std::map<std::uint64_t, std::shared_ptr<PickleValue>> memo_;
};

}  // namespace

std::shared_ptr<PickleValue> parse_pickle(std::string_view bytes, const std::string& where) {
  return Reader(bytes, where).run();
}

std::shared_ptr<PickleValue> read_pickle(const std::filesystem::path& path) {
  const std::string bytes = read_file(path);
  return parse_pickle(bytes, path.string());
}

}  // namespace covernet::io
