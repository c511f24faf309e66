# sintonia_campaign: `sintonia campaign`'s pure part: the plan (canary, waves), the failure budget,
# which committed gains to roll back, the journal's lines and a resume from them, the report, and
# the flags. Pure: no transport, no clock, no thread (the shell is cli/src/campaign_main.cc).
add_library(sintonia_campaign STATIC src/campaign.cc src/campaign_args.cc)
target_include_directories(sintonia_campaign PUBLIC include)
target_link_libraries(sintonia_campaign PUBLIC sintonia_tune_args sintonia_fleet sintonia_json sintonia_wire
                      PRIVATE sintonia_text sintonia_gain_text sintonia_cli_args)
sintonia_strict(sintonia_campaign)

sintonia_gtest(campaign_test unit test/campaign_test.cc)
target_link_libraries(campaign_test PRIVATE sintonia_campaign)
