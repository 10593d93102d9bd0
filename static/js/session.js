// What the views share about the caller: the team (GET /team), set by main.js.
export const session = { team: null };
