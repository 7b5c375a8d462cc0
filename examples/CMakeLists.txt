# Every example scene runs as a ctest test (label regression) with short settings.
