# placeholder: simulator being written
