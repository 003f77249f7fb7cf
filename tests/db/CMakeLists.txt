qwr_test(db_tests SOURCES store_test.cc LIBS qwr_db)
