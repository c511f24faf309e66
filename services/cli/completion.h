#pragma once
// `sintonia completion bash`: the bash completion script. It holds no word of its own: it asks
// `sintonia --complete-words` for the commands, then each command (and subcommand) named on the
// line so far for its options and subcommands, which every program generates from its CLI11 App
// (sintonia/cli_args/cli_args.h). Without a matching word it completes file names.
namespace sintonia::cli {

inline constexpr const char* kBashCompletion = R"bash(# bash completion for sintonia: eval "$(sintonia completion bash)"
_sintonia() {
  local cur=${COMP_WORDS[COMP_CWORD]} words w i
  local -a ask=("${COMP_WORDS[0]}") reply=()
  words=$("${ask[@]}" --complete-words 2>/dev/null)
  for ((i = 1; i < COMP_CWORD; i++)); do
    w=${COMP_WORDS[i]}
    [[ $w == -* ]] && continue
    if [[ $'\n'$words$'\n' == *$'\n'$w$'\n'* ]]; then  # a (sub)command: ask it for its words
      ask+=("$w")
      words=$("${ask[@]}" --complete-words 2>/dev/null)
    fi
  done
  for w in $words; do
    [[ ($cur == -* || $w != -*) && $w == "$cur"* ]] && reply+=("$w")
  done
  if [[ ${#reply[@]} -eq 0 && $cur != -* ]]; then
    mapfile -t reply < <(compgen -f -- "$cur")
  fi
  COMPREPLY=("${reply[@]}")
}
complete -F _sintonia sintonia
)bash";

}  // namespace sintonia::cli
