#pragma once
// One writer per output folder. A run that writes a folder (simulate, fit,
// recover, study) holds an advisory lock (flock) on FOLDER/.sootfit.lock for
// as long as it runs; the file holds the pid of the run that has the lock. A
// second run into the same folder stops at once with an InputError (exit code
// 2) naming the folder and that pid. The lock goes with the process (also when
// it is killed); the file stays, empty of meaning until the next run locks it.
#include <string>

namespace sootfit {

inline constexpr const char* kFolderLockName = ".sootfit.lock";

class FolderLock {
 public:
  // Takes the lock of an existing folder without waiting. Throws InputError
  // (file: the folder) when another process holds it, std::runtime_error when
  // the lock file cannot be created.
  explicit FolderLock(const std::string& folder);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace sootfit
