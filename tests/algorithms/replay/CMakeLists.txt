qwr_test(replay_tests SANITIZER SOURCES replay_buffer_test.cc shuffled_epochs_test.cc td_lambda_test.cc LIBS
         qwr_replay)
