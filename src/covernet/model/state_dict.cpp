#include "covernet/model/state_dict.hpp"

#include <caffe2/serialize/inline_container.h>
#include <torch/csrc/jit/serialization/pickle.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <unordered_map>

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::model {

namespace {

// A value of the pickle machine. Only what state-dict pickles hold.
struct Value;
using ValuePtr = std::shared_ptr<Value>;
struct Value {
  enum class Kind { kNone, kBool, kInt, kFloat, kString, kTuple, kList, kDict, kGlobal, kStorage, kTensor };
  Kind kind = Kind::kNone;
  bool b = false;
  std::int64_t i = 0;
  double f = 0.0;
  std::string s;                                   // string; global "module.name"
  std::vector<ValuePtr> items;                     // tuple, list
  std::vector<std::pair<ValuePtr, ValuePtr>> dict; // in insertion order
  at::Tensor tensor;                               // storage (1-D) or tensor
};

ValuePtr make(Value::Kind kind) {
  auto v = std::make_shared<Value>();
  v->kind = kind;
  return v;
}

const char* kind_name(Value::Kind k) {
  switch (k) {
    case Value::Kind::kNone: return "None";
    case Value::Kind::kBool: return "bool";
    case Value::Kind::kInt: return "int";
    case Value::Kind::kFloat: return "float";
    case Value::Kind::kString: return "str";
    case Value::Kind::kTuple: return "tuple";
    case Value::Kind::kList: return "list";
    case Value::Kind::kDict: return "dict";
    case Value::Kind::kGlobal: return "global";
    case Value::Kind::kStorage: return "storage";
    case Value::Kind::kTensor: return "tensor";
  }
  return "?";
}

// Storage class name -> dtype (torch.save writes the legacy typed-storage names).
std::optional<at::ScalarType> storage_dtype(const std::string& global) {
  static const std::map<std::string, at::ScalarType> kTypes = {
      {"torch.FloatStorage", at::kFloat},   {"torch.DoubleStorage", at::kDouble},
      {"torch.HalfStorage", at::kHalf},     {"torch.BFloat16Storage", at::kBFloat16},
      {"torch.LongStorage", at::kLong},     {"torch.IntStorage", at::kInt},
      {"torch.ShortStorage", at::kShort},   {"torch.CharStorage", at::kChar},
      {"torch.ByteStorage", at::kByte},     {"torch.BoolStorage", at::kBool},
  };
  const auto it = kTypes.find(global);
  if (it == kTypes.end()) return std::nullopt;
  return it->second;
}

class Machine {
 public:
  Machine(std::string where, const std::string& pickle, caffe2::serialize::PyTorchStreamReader& reader)
      : where_(std::move(where)), p_(pickle), reader_(reader) {}

  ValuePtr run() {
    while (true) {
      if (pos_ >= p_.size()) fail("the pickle ends without STOP");
      op_offset_ = pos_;
      const auto op = static_cast<unsigned char>(p_[pos_++]);
      switch (op) {
        case 0x80: take(1); break;  // PROTO
        case 0x95: take(8); break;  // FRAME
        case '.': {                 // STOP
          if (stack_.size() != 1 || !marks_.empty()) fail("STOP with a stack of " + std::to_string(stack_.size()));
          return stack_.back();
        }
        case '(': marks_.push_back(stack_.size()); break;  // MARK
        case 'c': {                                         // GLOBAL
          const std::string module = line();
          const std::string name = line();
          push_global(module + "." + name);
          break;
        }
        case 0x93: {  // STACK_GLOBAL
          const ValuePtr name = pop(), module = pop();
          if (name->kind != Value::Kind::kString || module->kind != Value::Kind::kString) fail("STACK_GLOBAL of non-strings");
          push_global(module->s + "." + name->s);
          break;
        }
        case 'q': memo_[u8()] = top(); break;      // BINPUT
        case 'r': memo_[u32()] = top(); break;     // LONG_BINPUT
        case 0x94: memo_[memo_.size()] = top(); break;  // MEMOIZE
        case 'h': push(get(u8())); break;          // BINGET
        case 'j': push(get(u32())); break;         // LONG_BINGET
        case ')': push(make(Value::Kind::kTuple)); break;  // EMPTY_TUPLE
        case 't': {                                        // TUPLE
          auto t = make(Value::Kind::kTuple);
          t->items = pop_to_mark();
          push(t);
          break;
        }
        case 0x85: case 0x86: case 0x87: {  // TUPLE1..3
          const std::size_t n = op - 0x84u;
          if (stack_.size() < n + floor()) fail("TUPLE" + std::to_string(n) + " on a short stack");
          auto t = make(Value::Kind::kTuple);
          t->items.assign(stack_.end() - static_cast<std::ptrdiff_t>(n), stack_.end());
          stack_.resize(stack_.size() - n);
          push(t);
          break;
        }
        case ']': push(make(Value::Kind::kList)); break;  // EMPTY_LIST
        case 'l': {                                       // LIST
          auto l = make(Value::Kind::kList);
          l->items = pop_to_mark();
          push(l);
          break;
        }
        case 'a': {  // APPEND
          const ValuePtr v = pop();
          list_at_top()->items.push_back(v);
          break;
        }
        case 'e': {  // APPENDS
          auto items = pop_to_mark();
          auto& l = list_at_top()->items;
          l.insert(l.end(), items.begin(), items.end());
          break;
        }
        case '}': push(make(Value::Kind::kDict)); break;  // EMPTY_DICT
        case 'd': {                                       // DICT
          auto items = pop_to_mark();
          auto d = make(Value::Kind::kDict);
          add_items(*d, items);
          push(d);
          break;
        }
        case 's': {  // SETITEM
          const ValuePtr v = pop(), k = pop();
          add_items(*dict_at_top(), {k, v});
          break;
        }
        case 'u': {  // SETITEMS
          auto items = pop_to_mark();
          add_items(*dict_at_top(), items);
          break;
        }
        case 'X': push_string(u32()); break;      // BINUNICODE
        case 0x8c: push_string(u8()); break;      // SHORT_BINUNICODE
        case 0x8d: push_string(u64()); break;     // BINUNICODE8
        case 'J': {                               // BININT
          const std::uint32_t u = u32();
          std::int32_t v;
          std::memcpy(&v, &u, 4);
          push_int(v);
          break;
        }
        case 'K': push_int(u8()); break;          // BININT1
        case 'M': {                               // BININT2
          const std::uint32_t lo = u8(), hi = u8();
          push_int(static_cast<std::int64_t>(lo | (hi << 8)));
          break;
        }
        case 0x8a: {  // LONG1: n bytes, two's complement, little-endian
          const std::size_t n = u8();
          if (n > 8) fail("LONG1 of " + std::to_string(n) + " bytes (more than 64 bits)");
          const std::string bytes = take(n);
          std::uint64_t u = 0;
          for (std::size_t k = 0; k < n; ++k) u |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes[k])) << (8 * k);
          if (n > 0 && n < 8 && (static_cast<unsigned char>(bytes[n - 1]) & 0x80)) u |= ~std::uint64_t{0} << (8 * n);
          std::int64_t v;
          std::memcpy(&v, &u, 8);
          push_int(v);
          break;
        }
        case 'G': {  // BINFLOAT: big-endian double
          const std::string bytes = take(8);
          std::uint64_t u = 0;
          for (int k = 0; k < 8; ++k) u = (u << 8) | static_cast<unsigned char>(bytes[k]);
          auto v = make(Value::Kind::kFloat);
          std::memcpy(&v->f, &u, 8);
          push(v);
          break;
        }
        case 'N': push(make(Value::Kind::kNone)); break;
        case 0x88: case 0x89: {  // NEWTRUE, NEWFALSE
          auto v = make(Value::Kind::kBool);
          v->b = op == 0x88;
          push(v);
          break;
        }
        case 'Q': push(persistent_load(pop())); break;  // BINPERSID
        case 'R': {                                     // REDUCE
          const ValuePtr args = pop(), callable = pop();
          push(reduce(*callable, *args));
          break;
        }
        case 'b': {  // BUILD: only a dict's attributes (state_dict()._metadata), dropped
          pop();
          if (top()->kind != Value::Kind::kDict) fail(std::string("BUILD on a ") + kind_name(top()->kind));
          break;
        }
        default: {
          char hex[8];
          std::snprintf(hex, sizeof hex, "0x%02x", op);
          fail(std::string("unsupported pickle opcode ") + hex);
        }
      }
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(located(where_, "data.pkl byte " + std::to_string(op_offset_) + ": " + what +
                                        " (not a state dict of tensors as torch.save writes it)"));
  }

  std::string take(std::size_t n) {
    if (n > p_.size() - pos_) fail("truncated");
    std::string out = p_.substr(pos_, n);
    pos_ += n;
    return out;
  }
  std::uint64_t le(std::size_t n) {
    const std::string b = take(n);
    std::uint64_t u = 0;
    for (std::size_t k = 0; k < n; ++k) u |= static_cast<std::uint64_t>(static_cast<unsigned char>(b[k])) << (8 * k);
    return u;
  }
  std::uint32_t u8() { return static_cast<std::uint32_t>(le(1)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(le(4)); }
  std::uint64_t u64() { return le(8); }
  std::string line() {
    const std::size_t end = p_.find('\n', pos_);
    if (end == std::string::npos) fail("unterminated GLOBAL name");
    std::string out = p_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return out;
  }

  std::size_t floor() const { return marks_.empty() ? 0 : marks_.back(); }
  void push(ValuePtr v) { stack_.push_back(std::move(v)); }
  ValuePtr top() const {
    if (stack_.size() <= floor()) fail("empty stack");
    return stack_.back();
  }
  ValuePtr pop() {
    ValuePtr v = top();
    stack_.pop_back();
    return v;
  }
  std::vector<ValuePtr> pop_to_mark() {
    if (marks_.empty()) fail("no MARK");
    const std::size_t m = marks_.back();
    marks_.pop_back();
    std::vector<ValuePtr> out(stack_.begin() + static_cast<std::ptrdiff_t>(m), stack_.end());
    stack_.resize(m);
    return out;
  }
  ValuePtr get(std::size_t key) const {
    const auto it = memo_.find(key);
    if (it == memo_.end()) fail("memo key " + std::to_string(key) + " not set");
    return it->second;
  }
  void push_string(std::uint64_t n) {
    if (n > p_.size() - pos_) fail("truncated string");
    auto v = make(Value::Kind::kString);
    v->s = take(static_cast<std::size_t>(n));
    push(v);
  }
  void push_int(std::int64_t i) {
    auto v = make(Value::Kind::kInt);
    v->i = i;
    push(v);
  }
  void push_global(const std::string& name) {
    static const char* kAllowed[] = {"collections.OrderedDict", "torch._utils._rebuild_tensor_v2",
                                     "torch._utils._rebuild_parameter", "torch.jit._pickle.restore_type_tag"};
    bool ok = storage_dtype(name).has_value();
    for (const char* a : kAllowed) ok = ok || name == a;
    if (!ok) fail("global '" + name + "' is not allowed");
    auto v = make(Value::Kind::kGlobal);
    v->s = name;
    push(v);
  }
  ValuePtr list_at_top() {
    ValuePtr l = top();
    if (l->kind != Value::Kind::kList) fail(std::string("APPEND to a ") + kind_name(l->kind));
    return l;
  }
  ValuePtr dict_at_top() {
    ValuePtr d = top();
    if (d->kind != Value::Kind::kDict) fail(std::string("SETITEM on a ") + kind_name(d->kind));
    return d;
  }
  void add_items(Value& d, const std::vector<ValuePtr>& kv) {
    if (kv.size() % 2 != 0) fail("odd number of dict items");
    for (std::size_t k = 0; k < kv.size(); k += 2) d.dict.emplace_back(kv[k], kv[k + 1]);
  }

  // ('storage', torch.<T>Storage, key, location, numel) -> the storage as a 1-D tensor.
  ValuePtr persistent_load(const ValuePtr& pid) {
    const auto& t = pid->items;
    if (pid->kind != Value::Kind::kTuple || t.size() != 5 || t[0]->kind != Value::Kind::kString ||
        t[0]->s != "storage" || t[1]->kind != Value::Kind::kGlobal || t[2]->kind != Value::Kind::kString ||
        t[4]->kind != Value::Kind::kInt) {
      fail("persistent id is not ('storage', type, key, location, numel)");
    }
    const auto dtype = storage_dtype(t[1]->s);
    if (!dtype) fail("'" + t[1]->s + "' is not a storage type");
    const std::string& key = t[2]->s;
    if (const auto it = storages_.find(key); it != storages_.end()) return it->second;
    const std::int64_t numel = t[4]->i;
    if (numel < 0) fail("storage '" + key + "' has a negative size");
    const std::string record = "data/" + key;
    if (!reader_.hasRecord(record)) fail("storage record '" + record + "' is missing");
    auto [data, size] = reader_.getRecord(record);
    const std::size_t need = static_cast<std::size_t>(numel) * at::elementSize(*dtype);
    if (size < need) {
      fail("storage record '" + record + "' holds " + std::to_string(size) + " bytes, " +
           std::to_string(need) + " needed");
    }
    auto v = make(Value::Kind::kStorage);
    v->tensor = at::empty({numel}, at::TensorOptions().dtype(*dtype));
    if (need > 0) std::memcpy(v->tensor.data_ptr(), data.get(), need);
    storages_[key] = v;
    return v;
  }

  ValuePtr reduce(const Value& callable, const Value& args) {
    if (callable.kind != Value::Kind::kGlobal) fail(std::string("REDUCE of a ") + kind_name(callable.kind));
    if (args.kind != Value::Kind::kTuple) fail("REDUCE arguments are not a tuple");
    const auto& a = args.items;
    if (callable.s == "collections.OrderedDict") {
      auto d = make(Value::Kind::kDict);
      if (a.empty()) return d;
      if (a.size() == 1 && (a[0]->kind == Value::Kind::kList || a[0]->kind == Value::Kind::kTuple)) {
        for (const auto& kv : a[0]->items) {
          if (kv->kind != Value::Kind::kTuple || kv->items.size() != 2) fail("OrderedDict item is not a pair");
          d->dict.emplace_back(kv->items[0], kv->items[1]);
        }
        return d;
      }
      fail("OrderedDict with unexpected arguments");
    }
    if (callable.s == "torch.jit._pickle.restore_type_tag") {
      if (a.size() != 2) fail("restore_type_tag needs 2 arguments");
      return a[0];
    }
    if (callable.s == "torch._utils._rebuild_parameter") {
      if (a.size() < 1 || a[0]->kind != Value::Kind::kTensor) fail("_rebuild_parameter of a non-tensor");
      return a[0];
    }
    if (callable.s == "torch._utils._rebuild_tensor_v2") {
      // (storage, storage_offset, size, stride, requires_grad, backward_hooks[, metadata])
      if (a.size() < 4 || a[0]->kind != Value::Kind::kStorage || a[1]->kind != Value::Kind::kInt ||
          a[2]->kind != Value::Kind::kTuple || a[3]->kind != Value::Kind::kTuple) {
        fail("_rebuild_tensor_v2 arguments are not (storage, offset, size, stride, ...)");
      }
      auto ints = [&](const Value& t, const char* what) {
        std::vector<std::int64_t> out;
        for (const auto& e : t.items) {
          if (e->kind != Value::Kind::kInt || e->i < 0) fail(std::string("tensor ") + what + " is not a tuple of ints >= 0");
          out.push_back(e->i);
        }
        return out;
      };
      const std::vector<std::int64_t> sizes = ints(*a[2], "size"), strides = ints(*a[3], "stride");
      if (sizes.size() != strides.size()) fail("tensor size and stride differ in length");
      const std::int64_t offset = a[1]->i;
      const std::int64_t storage_numel = a[0]->tensor.numel();
      // The last element the view touches must lie in the storage.
      std::int64_t last = offset;
      bool empty = false;
      for (std::size_t d = 0; d < sizes.size(); ++d) {
        if (sizes[d] == 0) empty = true;
        else last += (sizes[d] - 1) * strides[d];
      }
      if (offset < 0 || (!empty && last >= storage_numel)) {
        fail("tensor view [offset " + std::to_string(offset) + "] reaches past its storage of " +
             std::to_string(storage_numel) + " elements");
      }
      auto v = make(Value::Kind::kTensor);
      v->tensor = empty ? at::empty(sizes, a[0]->tensor.options())
                        : a[0]->tensor.as_strided(sizes, strides, offset).contiguous().clone();
      return v;
    }
    fail("REDUCE of '" + callable.s + "'");  // a storage type called as a function
  }

  std::string where_;
  const std::string& p_;
  caffe2::serialize::PyTorchStreamReader& reader_;
  std::size_t pos_ = 0, op_offset_ = 0;
  std::vector<ValuePtr> stack_;
  std::vector<std::size_t> marks_;
  std::unordered_map<std::size_t, ValuePtr> memo_;
  std::unordered_map<std::string, ValuePtr> storages_;
};

}  // namespace

NamedTensors read_state_dict(const std::filesystem::path& path) {
  const std::string where = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(located(where, "cannot open the weights file"));
  char magic[4] = {};
  in.read(magic, 4);
  if (in.gcount() != 4 || std::memcmp(magic, "PK\x03\x04", 4) != 0) {
    throw InputError(located(where, "not a zip-format torch.save file (a legacy pre-1.6 torch.save or another "
                                    "format?); re-save it with torch >= 1.6: torch.save(model.state_dict(), path)"));
  }
  in.seekg(0);
  std::unique_ptr<caffe2::serialize::PyTorchStreamReader> reader;
  std::string pickle;
  try {
    reader = std::make_unique<caffe2::serialize::PyTorchStreamReader>(&in);
    if (!reader->hasRecord("data.pkl")) throw InputError(located(where, "the archive has no data.pkl"));
    auto [data, size] = reader->getRecord("data.pkl");
    pickle.assign(static_cast<const char*>(data.get()), size);
  } catch (const c10::Error& e) {
    throw InputError(located(where, std::string("not a readable torch.save archive: ") + e.what_without_backtrace()));
  }
  Machine machine(where, pickle, *reader);
  const ValuePtr root = machine.run();
  if (root->kind != Value::Kind::kDict) {
    throw InputError(located(where, std::string("holds a ") + kind_name(root->kind) + ", not a state dict"));
  }
  NamedTensors out;
  for (const auto& [k, v] : root->dict) {
    if (k->kind != Value::Kind::kString) throw InputError(located(where, "a state-dict key is not a string"));
    if (v->kind != Value::Kind::kTensor) {
      throw InputError(located(where, "entry '" + k->s + "' is a " + kind_name(v->kind) + ", not a tensor"));
    }
    out.emplace_back(k->s, v->tensor);
  }
  return out;
}

void write_state_dict(const std::filesystem::path& path, const NamedTensors& tensors) {
  c10::Dict<std::string, at::Tensor> dict;
  for (const auto& [name, t] : tensors) {
    if (dict.contains(name)) throw std::invalid_argument("write_state_dict: duplicate name " + name);
    dict.insert(name, t.detach().cpu().contiguous());
  }
  const std::vector<char> bytes = torch::jit::pickle_save(c10::IValue(dict));
  io::write_file_atomic(path, [&](std::ostream& os) { os.write(bytes.data(), static_cast<std::streamsize>(bytes.size())); });
}

}  // namespace covernet::model
