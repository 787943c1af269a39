#include <iostream>

#include "vilc/app/cli.h"

int main(int argc, char** argv) { return vilc::RunVilc(argc, argv, std::cout, std::cerr); }
