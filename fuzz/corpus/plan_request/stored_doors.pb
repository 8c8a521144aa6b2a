

doors