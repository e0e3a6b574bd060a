namespace sootfit {}
