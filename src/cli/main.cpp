#include <iostream>
int main() { std::cout << "sootfit\n"; return 0; }
