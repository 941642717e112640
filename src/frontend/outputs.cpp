#include "starhorizon/frontend/outputs.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <mutex>
#include <ostream>
#include <streambuf>
#include <string_view>
#include <tuple>

#include "starhorizon/error.hpp"
#include "starhorizon/frontend/exit_status.hpp"

namespace starhorizon::frontend {

namespace fs = std::filesystem;

namespace {

// --- the temporary files in the making, for a signal handler --------------------------------

// A signal handler may only unlink what it finds here: fixed buffers (never freed, so a handler
// never reads freed memory) and a state a slot, claimed with atomics (lock-free, so
// async-signal-safe).
constexpr std::size_t max_pending = 32;
constexpr std::size_t max_pending_path = 4096;  // PATH_MAX: no longer path can be unlinked
enum SlotState : int { free_slot = 0, filling = 1, ready = 2 };
std::array<std::atomic<int>, max_pending> slot_state{};
std::array<std::array<char, max_pending_path>, max_pending> slot_path{};
static_assert(std::atomic<int>::is_always_lock_free);

// Registers a temporary file; returns its slot, or max_pending when none is free (or the path
// does not fit), and then only a signal may leave that file behind.
std::size_t register_pending(const std::string& path) noexcept {
    if (path.size() >= max_pending_path) return max_pending;
    for (std::size_t i = 0; i < max_pending; ++i) {
        int expected = free_slot;
        if (slot_state[i].compare_exchange_strong(expected, filling)) {
            std::memcpy(slot_path[i].data(), path.c_str(), path.size() + 1);
            slot_state[i].store(ready);
            return i;
        }
    }
    return max_pending;
}

void release_pending(std::size_t slot) noexcept {
    if (slot < max_pending) slot_state[slot].store(free_slot);
}

// --- the termination signals, while outputs are written --------------------------------------

// The signals whose default action ends the process, which would leave the temporary files.
constexpr std::array<int, 11> termination_signals = {SIGHUP,  SIGINT,  SIGQUIT, SIGTERM, SIGPIPE, SIGXFSZ,
                                                     SIGXCPU, SIGALRM, SIGUSR1, SIGUSR2, SIGABRT};

extern "C" void remove_and_reraise(int signal_number) {
    remove_pending_files();
    std::signal(signal_number, SIG_DFL);  // the default action, as if this handler were not there
    std::raise(signal_number);            // delivered when the handler returns (it is blocked here)
}

sigset_t termination_set() {
    sigset_t set;
    sigemptyset(&set);
    for (const int s : termination_signals) sigaddset(&set, s);
    return set;
}

// Installs remove_and_reraise for every termination signal whose action is the default, for the
// time any write_all() runs (nested and concurrent ones share it), then puts the actions back.
class SignalCleanup {
public:
    SignalCleanup() {
        const std::lock_guard<std::mutex> lock(mutex());
        if (depth()++ > 0) return;
        for (std::size_t i = 0; i < termination_signals.size(); ++i) {
            struct sigaction current {};
            installed()[i] = false;
            if (::sigaction(termination_signals[i], nullptr, &current) != 0 ||
                current.sa_handler != SIG_DFL || (current.sa_flags & SA_SIGINFO) != 0) {
                continue;  // the program handles or ignores it: leave it so
            }
            struct sigaction cleanup {};
            cleanup.sa_handler = remove_and_reraise;
            sigemptyset(&cleanup.sa_mask);
            installed()[i] = ::sigaction(termination_signals[i], &cleanup, nullptr) == 0;
        }
    }
    SignalCleanup(const SignalCleanup&) = delete;
    SignalCleanup& operator=(const SignalCleanup&) = delete;
    ~SignalCleanup() {
        const std::lock_guard<std::mutex> lock(mutex());
        if (--depth() > 0) return;
        for (std::size_t i = 0; i < termination_signals.size(); ++i) {
            if (!installed()[i]) continue;
            struct sigaction default_action {};
            default_action.sa_handler = SIG_DFL;
            sigemptyset(&default_action.sa_mask);
            ::sigaction(termination_signals[i], &default_action, nullptr);
        }
    }

private:
    static std::mutex& mutex() {
        static std::mutex m;
        return m;
    }
    static int& depth() {
        static int d = 0;
        return d;
    }
    static std::array<bool, termination_signals.size()>& installed() {
        static std::array<bool, termination_signals.size()> done{};
        return done;
    }
};

// Holds the termination signals back (in this thread) while it lives: a temporary file is
// registered as soon as it exists, and the renames are all done or none.
class SignalsHeld {
public:
    SignalsHeld() {
        const sigset_t set = termination_set();
        ::pthread_sigmask(SIG_BLOCK, &set, &saved_);
    }
    SignalsHeld(const SignalsHeld&) = delete;
    SignalsHeld& operator=(const SignalsHeld&) = delete;
    ~SignalsHeld() { ::pthread_sigmask(SIG_SETMASK, &saved_, nullptr); }

private:
    sigset_t saved_{};
};

// --- file identity ---------------------------------------------------------------------------

// What a path denotes, to tell whether two paths are one file.
struct FileId {
    bool exists = false;
    dev_t device = 0;
    ino_t inode = 0;
    bool null_device = false;
    std::string spelled;  // the path made absolute and normal, for files that do not exist yet
};

FileId identify(const std::string& path) {
    FileId id;
    struct stat st {};
    const int rc = path == "-" ? ::fstat(STDOUT_FILENO, &st) : ::stat(path.c_str(), &st);
    if (rc == 0) {
        id.exists = true;
        id.device = st.st_dev;
        id.inode = st.st_ino;
        id.null_device = S_ISCHR(st.st_mode) && major(st.st_rdev) == 1 && minor(st.st_rdev) == 3;
    }
    std::error_code ec;
    id.spelled = path == "-" ? std::string("<standard output>")
                             : fs::weakly_canonical(fs::absolute(path, ec), ec).string();
    return id;
}

bool same_file(const FileId& a, const FileId& b) {
    if (a.exists != b.exists) return false;
    return a.exists ? a.device == b.device && a.inode == b.inode : a.spelled == b.spelled;
}

std::string describe(const std::string& option, const std::string& path) {
    return path == "-" ? option + " - (standard output)" : option + " '" + path + "'";
}

// --- writing ---------------------------------------------------------------------------------

// An ostream buffer over a file descriptor that remembers the errno of the write that failed,
// so that "cannot write" can say why.
class FdBuffer : public std::streambuf {
public:
    explicit FdBuffer(int fd) : fd_(fd), buffer_(1 << 16) {
        setp(buffer_.data(), buffer_.data() + buffer_.size());
    }
    FdBuffer(const FdBuffer&) = delete;
    FdBuffer& operator=(const FdBuffer&) = delete;
    ~FdBuffer() override = default;
    [[nodiscard]] int error() const { return error_; }

protected:
    int_type overflow(int_type c) override {
        if (!drain()) return traits_type::eof();
        if (!traits_type::eq_int_type(c, traits_type::eof())) {
            *pptr() = traits_type::to_char_type(c);
            pbump(1);
        }
        return traits_type::not_eof(c);
    }
    int sync() override { return drain() ? 0 : -1; }

private:
    bool drain() {
        const char* p = pbase();
        while (p < pptr()) {
            const ssize_t n = ::write(fd_, p, static_cast<std::size_t>(pptr() - p));
            if (n < 0) {
                if (errno == EINTR) continue;
                error_ = errno;
                return false;
            }
            p += n;
        }
        setp(buffer_.data(), buffer_.data() + buffer_.size());
        return true;
    }
    int fd_;
    std::vector<char> buffer_;
    int error_ = 0;
};

// Writes one output through a descriptor; "" on success, else the reason.
std::string write_to(int fd, const Outputs::Writer& writer) {
    FdBuffer buffer(fd);
    std::ostream out(&buffer);
    writer(out);
    out.flush();
    if (out) return "";
    return buffer.error() != 0 ? std::strerror(buffer.error()) : "the write failed";
}

// A file output in the making: its temporary file beside the destination, renamed at the end.
struct Pending {
    std::string option, path;
    fs::path destination, temporary;
    std::size_t slot = max_pending;  // its registration for the signal handler
};

[[noreturn]] void cannot_write(const std::string& option, const std::string& path, const std::string& why) {
    throw Error(ErrorCode::io, "cannot write " + describe(option, path) + ": " + why);
}

// The destination folders, each open and locked (flock) while it lives, in the order of their
// device and inode numbers so that two commands that share folders cannot deadlock.
class FolderLocks {
public:
    explicit FolderLocks(const std::vector<Pending>& pending) {
        std::vector<std::tuple<dev_t, ino_t, int>> folders;
        for (const Pending& p : pending) {
            const int fd = ::open(p.destination.parent_path().c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
            struct stat st {};
            if (fd < 0) continue;  // a folder that cannot be read: written without the lock
            if (::fstat(fd, &st) != 0 || std::any_of(folders.begin(), folders.end(), [&](const auto& f) {
                    return std::get<0>(f) == st.st_dev && std::get<1>(f) == st.st_ino;
                })) {
                ::close(fd);
                continue;
            }
            folders.emplace_back(st.st_dev, st.st_ino, fd);
        }
        std::sort(folders.begin(), folders.end());
        for (const auto& f : folders) {
            fds_.push_back(std::get<2>(f));
            while (::flock(fds_.back(), LOCK_EX) != 0 && errno == EINTR) {
            }
        }
    }
    FolderLocks(const FolderLocks&) = delete;
    FolderLocks& operator=(const FolderLocks&) = delete;
    ~FolderLocks() {
        for (const int fd : fds_) ::close(fd);  // closing the last descriptor releases the lock
    }

private:
    std::vector<int> fds_;
};

}  // namespace

void remove_pending_files() noexcept {
    for (std::size_t i = 0; i < max_pending; ++i) {
        if (slot_state[i].load() == ready) ::unlink(slot_path[i].data());
    }
}

void Outputs::input(const std::string& what, const std::string& path) {
    if (!path.empty()) inputs_.emplace_back(what, path);
}

void Outputs::output(const std::string& option, const std::string& path, Writer writer) {
    if (!path.empty()) outputs_.push_back({option, path, std::move(writer), false});
}

void Outputs::primary(const std::string& option, const std::string& path, Writer writer) {
    outputs_.push_back({option, path, std::move(writer), true});
}

void Outputs::check() const {
    // The primary output takes standard output only when no other output asked for it.
    const auto effective = [&](const Output& o) {
        if (!o.primary || !o.path.empty()) return o.path;
        for (const Output& other : outputs_) {
            if (!other.primary && other.path == "-") return std::string();
        }
        return std::string("-");
    };
    std::vector<std::pair<const Output*, std::string>> used;
    for (const Output& o : outputs_) {
        const std::string path = effective(o);
        if (!path.empty()) used.emplace_back(&o, path);
    }
    std::vector<FileId> input_ids;
    input_ids.reserve(inputs_.size());
    for (const auto& input : inputs_) input_ids.push_back(identify(input.second));
    for (std::size_t i = 0; i < used.size(); ++i) {
        const Output& o = *used[i].first;
        const FileId id = identify(used[i].second);
        for (std::size_t k = 0; k < inputs_.size(); ++k) {
            if (same_file(id, input_ids[k])) {
                const auto& [what, path] = inputs_[k];
                std::string message = describe(o.option, used[i].second);
                message.append(" is ").append(what).append(" '").append(path);
                message.append("', an input: refusing to overwrite it");
                throw UsageError(message);
            }
        }
        for (std::size_t k = 0; k < i; ++k) {
            const Output& other = *used[k].first;
            if (used[i].second == "-" && used[k].second == "-") {
                throw UsageError(describe(other.option, "-") + " and " + describe(o.option, "-") +
                                 " would mix on standard output: give one of them a file");
            }
            if (same_file(id, identify(used[k].second)) && !id.null_device) {
                throw UsageError(describe(other.option, used[k].second) + " and " +
                                 describe(o.option, used[i].second) +
                                 " are the same file: each output needs its own");
            }
        }
    }
}

void Outputs::write_all() {
    check();
    const SignalCleanup cleanup;
    std::vector<Pending> pending;
    const auto discard = [&pending] {
        for (Pending& p : pending) {
            std::error_code ec;
            fs::remove(p.temporary, ec);
            release_pending(p.slot);
        }
        pending.clear();
    };
    std::vector<const Output*> to_stdout;
    bool primary_on_stdout = true;
    for (const Output& o : outputs_) {
        if (!o.primary && o.path == "-") primary_on_stdout = false;
    }
    try {
        for (const Output& o : outputs_) {
            if (o.path == "-" || (o.primary && o.path.empty())) {
                if (o.path == "-" || primary_on_stdout) to_stdout.push_back(&o);
                continue;
            }
            struct stat st {};
            const bool exists = ::stat(o.path.c_str(), &st) == 0;
            if (exists && !S_ISREG(st.st_mode)) {
                // A device or a pipe (/dev/null, a FIFO): written as it is, there is nothing to rename.
                const int fd = ::open(o.path.c_str(), O_WRONLY | O_CLOEXEC);
                if (fd < 0) cannot_write(o.option, o.path, std::strerror(errno));
                const std::string why = write_to(fd, o.writer);
                ::close(fd);
                if (!why.empty()) cannot_write(o.option, o.path, why);
                continue;
            }
            std::error_code ec;
            Pending p{o.option, o.path, exists ? fs::canonical(o.path, ec) : fs::absolute(o.path, ec), {}};
            if (ec) cannot_write(o.option, o.path, ec.message());
            std::string name =
                (p.destination.parent_path() / ("." + p.destination.filename().string() + ".XXXXXX"))
                    .string();
            int fd = -1;
            {
                // No signal between the file's creation and its registration.
                const SignalsHeld held;
                fd = ::mkstemp(name.data());
                if (fd >= 0) {
                    p.temporary = name;
                    p.slot = register_pending(name);
                    pending.push_back(std::move(p));
                }
            }
            if (fd < 0) cannot_write(o.option, o.path, std::strerror(errno));
            // The mode a new file gets (or the one the file had), not mkstemp's 0600.
            mode_t mode = 0;
            if (exists) {
                mode = st.st_mode & 07777;
            } else {
                const mode_t mask = ::umask(0);
                ::umask(mask);
                mode = 0666 & ~mask;
            }
            std::string why;
            try {
                why = ::fchmod(fd, mode) == 0 ? write_to(fd, o.writer) : std::strerror(errno);
            } catch (...) {
                ::close(fd);
                throw;
            }
            if (why.empty() && ::fsync(fd) != 0) why = std::strerror(errno);
            if (::close(fd) != 0 && why.empty()) why = std::strerror(errno);
            if (!why.empty()) cannot_write(o.option, o.path, why);
        }
        // Standard output last: a file that fails leaves nothing on it.
        for (const Output* o : to_stdout) {
            const std::string why = write_to(STDOUT_FILENO, o->writer);
            if (!why.empty()) cannot_write(o->option, "-", why);
        }
    } catch (...) {
        discard();
        throw;
    }
    // Published together: every destination folder locked, no signal in between.
    const SignalsHeld held;
    const FolderLocks locks(pending);
    for (std::size_t i = 0; i < pending.size(); ++i) {
        std::error_code ec;
        fs::rename(pending[i].temporary, pending[i].destination, ec);
        release_pending(pending[i].slot);
        if (ec) {
            const Pending failed = pending[i];
            pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(i) + 1);
            discard();
            std::error_code ignored;
            fs::remove(failed.temporary, ignored);
            cannot_write(failed.option, failed.path, ec.message());
        }
    }
}

namespace {

void write_stderr(std::string_view text) noexcept {
    const char* p = text.data();
    std::size_t left = text.size();
    while (left > 0) {
        const ssize_t n = ::write(STDERR_FILENO, p, left);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return;
        p += n;
        left -= static_cast<std::size_t>(n);
    }
}

[[noreturn]] void on_terminate() noexcept {
    remove_pending_files();
    const std::exception_ptr error = std::current_exception();
    if (error) {
        const Failure failure = failure_of(error);
        // (when even the message could not be made, there is no memory left for it)
        write_stderr(failure.message.empty() ? std::string_view("starhorizon: out of memory")
                                             : failure.message);
    } else {
        write_stderr("starhorizon: internal error: std::terminate called without an exception");
    }
    write_stderr("\n");
    std::_Exit(static_cast<int>(ExitStatus::internal));
}

}  // namespace

void install_terminate_handler() {
    std::set_terminate(on_terminate);
}

}  // namespace starhorizon::frontend
